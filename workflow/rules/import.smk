# Imported policies (imports.variants): instead of training, one job per (task, variant)
# reads the published file of every seed (imports.dir; the authors' layout) and writes the
# same policy.pt a training job writes, at the same paths, with the source file and its
# sha256 inside (swarmscale.policy.authors). Downstream rules (evaluate, aggregate, claims,
# figures) read it like any policy.pt; an imported variant has no curve.parquet, so the
# training table holds no rows for it. A missing file is named at parse time (common.smk).
# Logic: swarmscale.policy.authors; paths: TRAIN in common.smk.


rule import_policy:
    input:
        import_sources,
    output:
        policy=train_group_outputs("policy.pt", STUDY.seeds),
    wildcard_constraints:
        variant=variant_pattern(list(STUDY.imports.variants)),
    log:
        f"{RESULTS}/logs/import/task={{task}}/variant={{variant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/import/task={{task}}/variant={{variant}}.tsv"
    params:
        seeds=list(STUDY.seeds),
    threads: 1
    script:
        "../scripts/import_policy.py"
