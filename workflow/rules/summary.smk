# Per-size summary of the evaluation table (descriptive): per task, variant and N the
# mean, median and quartiles of terminal distance, the authors' hit count and "beginning"
# distance over all seeds x episodes, and per training seed. The numbers a comparison with
# the authors' reported protocol quotes. Logic: swarmscale.analysis.summary.


rule summary_table:
    input:
        eval=TABLES["eval"],
    output:
        table=SUMMARY_TABLE,
        rst=SUMMARY_RST,
    log:
        f"{RESULTS}/logs/report/summary_table.log",
    params:
        variants=SUMMARY_VARIANTS,
    threads: 1
    script:
        "../scripts/summary_table.py"
