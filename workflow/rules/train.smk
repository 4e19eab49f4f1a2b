# DGQL training (Algorithm 1, paper Table 2; issue 3): one job per
# (task, variant, seed) writes the best-by-validation checkpoint policy.pt and
# the per-episode learning curve curve.parquet (columns: docs/METRICS.md).
# Logic: swarmscale.train; targets: train_targets() in common.smk.


rule train:
    output:
        policy=f"{RESULTS}/train/task={{task}}/variant={{variant}}/seed={{seed}}/policy.pt",
        curve=f"{RESULTS}/train/task={{task}}/variant={{variant}}/seed={{seed}}/curve.parquet",
    log:
        f"{RESULTS}/logs/train/task={{task}}/variant={{variant}}/seed={{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/train/task={{task}}/variant={{variant}}/seed={{seed}}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=60,
    script:
        "../scripts/train.py"
