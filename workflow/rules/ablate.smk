# Ablations: one report section per enabled group of ablations.groups.
# Variants are config only (variants: name -> overrides); the train and evaluate
# rules handle any variant generically, so a group just names variants to compare.
# Logic: swarmscale.analysis.ablation (statistics), swarmscale.analysis.figures.fig_ablation.
# Resources: workflow/profiles (a group's statistics and figure fit in a small job).

rule ablation_group:
    input:
        eval=TABLES["eval"],
    output:
        comparisons=f"{ABLATION}/comparisons.parquet",
        degradation=f"{ABLATION}/degradation.parquet",
        summary=report(
            f"{ABLATION}/summary.html",
            caption="../../report/captions/ablation_summary.rst",
            category="Ablations",
            subcategory="{group}",
        ),
        pdf=figure_files("ablation_{group}")[0],
        png=report(
            figure_files("ablation_{group}")[1],
            caption="../../report/captions/ablation_figure.rst",
            category="Ablations",
            subcategory="{group}",
        ),
    log:
        f"{RESULTS}/logs/ablation/{{group}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/ablation/{{group}}.tsv"
    params:
        variants=group_variants,
        reference=STUDY.variants[0],  # the paper policy every ablation is compared with
        n_train=STUDY.train.n_agents,
        seed=STUDY.report.seed,
        n_boot=STUDY.report.n_boot,
    threads: 1
    script:
        "../scripts/ablation.py"


# Which paper-claim verdicts change when one choice (one ablation variant) is made another
# way: the claims on the variant against the claims on dgql restricted to the same seeds.
# Logic: swarmscale.analysis.sensitivity.
rule verdict_sensitivity:
    input:
        train=TABLES["train"],
        eval=TABLES["eval"],
        claims=STUDY.report.claims,
    output:
        table=SENSITIVITY_TABLE,
        rst=SENSITIVITY_RST,
    log:
        f"{RESULTS}/logs/ablation/verdict_sensitivity.log",
    benchmark:
        f"{RESULTS}/benchmarks/ablation/verdict_sensitivity.tsv"
    params:
        groups={g: list(v) for g, v in STUDY.ablation_groups.items()},
        seed=STUDY.report.seed,
        n_boot=STUDY.report.n_boot,
    threads: 1
    script:
        "../scripts/verdict_sensitivity.py"
