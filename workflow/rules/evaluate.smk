# Zero-shot evaluation (paper Section 5.2): every (task, variant) job
# runs, for every seed and N, evaluate.episodes greedy, decentralised episodes
# and writes episodes.parquet (metrics per episode), positions.parquet (the
# first evaluate.record_episodes episodes) and trajectories.mcap (Foxglove).
# Baselines (random, greedy) have no checkpoint input. The aggregate rules
# concatenate the explicit lists of job outputs into results/tables/.
# Logic: swarmscale.evaluation.evaluate, swarmscale.aggregate; columns: docs/METRICS.md.
# Paths: EVAL and TABLE in common.smk; resources come from the profiles.


# One job per (task, variant) evaluates every seed at every N of
# evaluate.n_agents and writes the per-(seed, N) files: all seeds of a size run
# in one VMAS batch, and process start and imports are paid once per
# (task, variant), not once per (seed, N) (`swarmscale bench eval` measures
# both). Main variants and baselines use study.seeds, ablation variants
# ablations.seeds.
rule evaluate_main:
    input:
        main_policies,
    output:
        episodes=eval_group_outputs("episodes.parquet", STUDY.seeds),
        positions=eval_group_outputs("positions.parquet", STUDY.seeds),
        mcap=eval_group_outputs("trajectories.mcap", STUDY.seeds),
    wildcard_constraints:
        variant=variant_pattern([*STUDY.variants, *STUDY.baselines]),
    log:
        f"{RESULTS}/logs/evaluate/task={{task}}/variant={{variant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate/task={{task}}/variant={{variant}}.tsv"
    params:
        jobs=eval_group_jobs(STUDY.seeds),
    threads: 1
    script:
        "../scripts/evaluate_group.py"


use rule evaluate_main as evaluate_ablation with:
    input:
        ablation_policies,
    output:
        episodes=eval_group_outputs("episodes.parquet", STUDY.ablation_seeds),
        positions=eval_group_outputs("positions.parquet", STUDY.ablation_seeds),
        mcap=eval_group_outputs("trajectories.mcap", STUDY.ablation_seeds),
    wildcard_constraints:
        variant=variant_pattern(STUDY.ablation_variants),
    params:
        jobs=eval_group_jobs(STUDY.ablation_seeds),


rule aggregate_eval:
    input:
        eval_targets("episodes.parquet"),
    output:
        TABLES["eval"],
    log:
        f"{RESULTS}/logs/aggregate/eval.log",
    params:
        table="eval",
    threads: 1
    script:
        "../scripts/aggregate.py"


rule aggregate_train:
    input:
        train_targets("curve.parquet"),
    output:
        TABLES["train"],
    log:
        f"{RESULTS}/logs/aggregate/train.log",
    params:
        table="train",
    threads: 1
    script:
        "../scripts/aggregate.py"


rule aggregate_positions:
    input:
        positions_targets(),
    output:
        TABLES["positions"],
    log:
        f"{RESULTS}/logs/aggregate/positions.log",
    params:
        table="positions",
    threads: 1
    script:
        "../scripts/aggregate.py"
