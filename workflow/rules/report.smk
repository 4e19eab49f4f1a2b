# Statistics, figures, report text and citable artefacts.
# Inputs: the aggregated tables results/tables/{train,eval,positions,bench}.parquet
# (written by the aggregation rules of the other stages) and the study's report settings
# (swarmscale.config.ReportConfig: bootstrap seed and size, figure sizes, claims.yaml).
# Logic: swarmscale.analysis.claims, swarmscale.analysis.figures, swarmscale.analysis.report,
# swarmscale.analysis.publish.

from swarmscale.analysis.figures.registry import FIGURES  # names, tables, categories only

rule stats_claims:
    input:
        train=TABLES["train"],
        eval=TABLES["eval"],
        claims=STUDY.report.claims,
    output:
        claims=CLAIMS,
        detail=CLAIMS_DETAIL,
    log:
        f"{RESULTS}/logs/report/stats_claims.log",
    benchmark:
        f"{RESULTS}/benchmarks/report/stats_claims.tsv"
    params:
        seed=STUDY.report.seed,
        n_boot=STUDY.report.n_boot,
        nested_seeds=STUDY.report.nested_seeds,
        nested_episodes=STUDY.report.nested_episodes,
    threads: 1
    script:
        "../scripts/stats.py"


# One rule per figure of the registry: a figure is one module and one caption, so
# adding one needs no rule here. The ablation figure is drawn per group by ablation_group.
for _fig in FIGURES:
    if not _fig.own_rule:
        continue
    _caption = f"../../report/captions/{_fig.name}.rst"
    _pdf, _png = figure_files(_fig.name)

    rule:
        name:
            f"figure_{_fig.name}"
        input:
            **{table: TABLES[table] for table in _fig.tables},
        output:
            pdf=report(_pdf, caption=_caption, category=_fig.category),
            png=report(_png, caption=_caption, category=_fig.category),
        log:
            f"{RESULTS}/logs/report/{_fig.name}.log",
        params:
            figure=_fig.name,
        threads: 1
        script:
            "../scripts/figures.py"


rule report_text:
    input:
        claims=CLAIMS,
        claims_detail=CLAIMS_DETAIL,
        claims_yaml=config["report"]["claims"],  # which claims each figure illustrates
        **TABLES,
    output:
        **{key: path for key, path in REPORT_TEXT.items() if key != "claims_html"},
        claims_html=report(REPORT_TEXT["claims_html"], caption="../../report/captions/claims.rst", category="Claims"),
        captions=CAPTION_FACTS,
    log:
        f"{RESULTS}/logs/report/report_text.log",
    params:
        figures=list(FIGURE_NAMES),
        variant=STUDY.variants[0],  # the main variant the single-policy figures draw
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
