# Statistics, figures, report text and citable artefacts (issue 7).
# Inputs: the aggregated tables results/tables/{train,eval,positions,bench}.parquet
# (written by the aggregation rules of the other stages) and config["report"]:
#   seed (bootstrap seed), n_boot, kde_sizes, trajectory_sizes, claims (claims.yaml path).
# Logic: swarmscale.analysis.claims, swarmscale.analysis.figures, swarmscale.analysis.report.

rule stats_claims:
    input:
        train=TABLES["train"],
        eval=TABLES["eval"],
        claims=config["report"]["claims"],
    output:
        claims=CLAIMS,
        detail=CLAIMS_DETAIL,
    log:
        f"{RESULTS}/logs/report/stats_claims.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/stats_claims.tsv"
    threads: 1
    script:
        "../scripts/stats.py"


rule figure_fig1_cost:
    input:
        bench=TABLES["bench"],
    output:
        pdf=report(f"{RESULTS}/figures/fig1_cost.pdf", caption="../../report/captions/fig1_cost.rst", category="Cost"),
        png=report(f"{RESULTS}/figures/fig1_cost.png", caption="../../report/captions/fig1_cost.rst", category="Cost"),
    log:
        f"{RESULTS}/logs/report/fig1_cost.log",
    params:
        figure="fig1_cost",
    threads: 1
    script:
        "../scripts/figures.py"


rule figure_fig4_training:
    input:
        train=TABLES["train"],
    output:
        pdf=report(f"{RESULTS}/figures/fig4_training.pdf", caption="../../report/captions/fig4_training.rst", category="Training"),
        png=report(f"{RESULTS}/figures/fig4_training.png", caption="../../report/captions/fig4_training.rst", category="Training"),
    log:
        f"{RESULTS}/logs/report/fig4_training.log",
    params:
        figure="fig4_training",
    threads: 1
    script:
        "../scripts/figures.py"


rule figure_fig5_scaling:
    input:
        eval=TABLES["eval"],
    output:
        pdf=report(f"{RESULTS}/figures/fig5_scaling.pdf", caption="../../report/captions/fig5_scaling.rst", category="Zero-shot scaling"),
        png=report(f"{RESULTS}/figures/fig5_scaling.png", caption="../../report/captions/fig5_scaling.rst", category="Zero-shot scaling"),
    log:
        f"{RESULTS}/logs/report/fig5_scaling.log",
    params:
        figure="fig5_scaling",
    threads: 1
    script:
        "../scripts/figures.py"


rule figure_fig6_kde:
    input:
        positions=TABLES["positions"],
    output:
        pdf=report(f"{RESULTS}/figures/fig6_kde.pdf", caption="../../report/captions/fig6_kde.rst", category="Zero-shot scaling"),
        png=report(f"{RESULTS}/figures/fig6_kde.png", caption="../../report/captions/fig6_kde.rst", category="Zero-shot scaling"),
    log:
        f"{RESULTS}/logs/report/fig6_kde.log",
    params:
        figure="fig6_kde",
    threads: 1
    script:
        "../scripts/figures.py"


rule figure_fig7_trajectories:
    input:
        positions=TABLES["positions"],
    output:
        pdf=report(f"{RESULTS}/figures/fig7_trajectories.pdf", caption="../../report/captions/fig7_trajectories.rst", category="Zero-shot scaling"),
        png=report(f"{RESULTS}/figures/fig7_trajectories.png", caption="../../report/captions/fig7_trajectories.rst", category="Zero-shot scaling"),
    log:
        f"{RESULTS}/logs/report/fig7_trajectories.log",
    params:
        figure="fig7_trajectories",
    threads: 1
    script:
        "../scripts/figures.py"


rule figure_fig_zero_shot:
    input:
        eval=TABLES["eval"],
    output:
        pdf=report(f"{RESULTS}/figures/fig_zero_shot.pdf", caption="../../report/captions/fig_zero_shot.rst", category="Zero-shot scaling"),
        png=report(f"{RESULTS}/figures/fig_zero_shot.png", caption="../../report/captions/fig_zero_shot.rst", category="Zero-shot scaling"),
    log:
        f"{RESULTS}/logs/report/fig_zero_shot.log",
    params:
        figure="fig_zero_shot",
    threads: 1
    script:
        "../scripts/figures.py"


rule report_text:
    input:
        claims=CLAIMS,
        claims_detail=CLAIMS_DETAIL,
        **TABLES,
    output:
        **{key: path for key, path in REPORT_TEXT.items() if key != "claims_html"},
        claims_html=report(REPORT_TEXT["claims_html"], caption="../../report/captions/claims.rst", category="Claims"),
        captions=CAPTION_FACTS,
    log:
        f"{RESULTS}/logs/report/report_text.log",
    params:
        figures=list(FIGURE_NAMES),
    threads: 1
    script:
        "../scripts/report_text.py"


rule resolved_config:
    output:
        RESOLVED_CONFIG,
    log:
        f"{RESULTS}/logs/report/resolved_config.log",
    threads: 1
    script:
        "../scripts/resolved_config.py"


rule manifest:
    input:
        list(manifest_entries()),
    output:
        MANIFEST,
    log:
        f"{RESULTS}/logs/report/manifest.log",
    params:
        rules=manifest_entries(),
    threads: 1
    script:
        "../scripts/manifest.py"


rule archive:
    input:
        MANIFEST,
    output:
        ARCHIVE,
    log:
        f"{RESULTS}/logs/report/archive.log",
    threads: 1
    script:
        "../scripts/archive.py"
