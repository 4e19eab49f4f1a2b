# DGQL training (Algorithm 1, paper Table 2): one job per (task, variant)
# trains every seed of the variant together (swarmscale.learn.train.train_seeds:
# one process, parameters stacked on a seed axis, every seed's environments in
# one VMAS batch, each seed with its own random streams) and writes each seed's
# best-by-validation checkpoint policy.pt and per-episode learning curve
# curve.parquet (columns: docs/METRICS.md) at the per-seed paths. Main variants
# use study.seeds, ablation variants ablations.seeds. Scale-aware variants
# (train.n_agents_range) draw N per seed, so their seeds cannot share a VMAS
# batch: rule train_seed runs them one job per seed.
# Logic: swarmscale.learn.train; paths: TRAIN and train_targets() in common.smk.
# Resources (mem_mb, runtime) come from the profiles (workflow/profiles/*).
# Trainings are the critical path of every study: `priority: 1` starts each one as
# soon as a core is free, before evaluations and figures of trainings already done.


rule train:
    output:
        policy=train_group_outputs("policy.pt", STUDY.seeds),
        curve=train_group_outputs("curve.parquet", STUDY.seeds),
    wildcard_constraints:
        variant=variant_pattern(stacked_variants(STUDY.variants)),
    log:
        f"{RESULTS}/logs/train/task={{task}}/variant={{variant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/train/task={{task}}/variant={{variant}}.tsv"
    params:
        seeds=list(STUDY.seeds),
    threads: 1
    priority: 1
    script:
        "../scripts/train.py"


use rule train as train_ablation with:
    output:
        policy=train_group_outputs("policy.pt", STUDY.ablation_seeds),
        curve=train_group_outputs("curve.parquet", STUDY.ablation_seeds),
    wildcard_constraints:
        variant=variant_pattern(stacked_variants(STUDY.ablation_variants)),
    params:
        seeds=list(STUDY.ablation_seeds),


rule train_seed:
    output:
        policy=f"{TRAIN}/policy.pt",
        curve=f"{TRAIN}/curve.parquet",
    wildcard_constraints:
        variant=variant_pattern(per_seed_variants()),
    log:
        f"{RESULTS}/logs/train/task={{task}}/variant={{variant}}/seed={{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/train/task={{task}}/variant={{variant}}/seed={{seed}}.tsv"
    params:
        seeds=wildcard_seed,
    threads: 1
    priority: 1
    script:
        "../scripts/train.py"
