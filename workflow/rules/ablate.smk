# Ablations (issue 6): one report section per enabled group of ablations.groups.
# Variants are config only (variants: name -> overrides); the train and evaluate
# rules handle any variant generically, so a group just names variants to compare.
# Logic: swarmscale.analysis.ablation (statistics), swarmscale.analysis.figures.fig_ablation.

rule ablation_group:
    input:
        eval=f"{RESULTS}/tables/eval.parquet",
    output:
        comparisons=f"{ABLATION_DIR}/group={{group}}/comparisons.parquet",
        degradation=f"{ABLATION_DIR}/group={{group}}/degradation.parquet",
        summary=report(
            f"{ABLATION_DIR}/group={{group}}/summary.html",
            caption="../../report/captions/ablation_summary.rst",
            category="Ablations",
            subcategory="{group}",
        ),
        pdf=f"{RESULTS}/figures/ablation_{{group}}.pdf",
        png=report(
            f"{RESULTS}/figures/ablation_{{group}}.png",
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
        n_train=STUDY.train.n_agents,
        seed=config["report"]["seed"],
        n_boot=config["report"]["n_boot"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    script:
        "../scripts/ablation.py"


# Which paper-claim verdicts change when one choice (one ablation variant) is made another
# way: the claims on the variant against the claims on dgql restricted to the same seeds.
# Logic: swarmscale.analysis.sensitivity.
rule verdict_sensitivity:
    input:
        train=TABLES["train"],
        eval=TABLES["eval"],
        claims=config["report"]["claims"],
    output:
        table=SENSITIVITY_TABLE,
        rst=SENSITIVITY_RST,
    log:
        f"{RESULTS}/logs/ablation/verdict_sensitivity.log",
    benchmark:
        f"{RESULTS}/benchmarks/ablation/verdict_sensitivity.tsv"
    params:
        groups={g: list(v) for g, v in STUDY.ablation_groups.items()},
    threads: 1
    script:
        "../scripts/verdict_sensitivity.py"
