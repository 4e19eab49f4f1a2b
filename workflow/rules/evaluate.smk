# Zero-shot evaluation (paper Section 5.2): every job runs, for every variant,
# seed and N it covers, evaluate.episodes greedy, decentralised episodes and writes episodes.parquet (metrics per episode), positions.parquet (the
# first evaluate.record_episodes episodes) and trajectories.mcap (Foxglove).
# Baselines (random, greedy) have no checkpoint input. The aggregate rules
# concatenate the explicit lists of job outputs into results/tables/.
# Logic: swarmscale.evaluation.evaluate, swarmscale.aggregate; columns: docs/METRICS.md.
# Paths: EVAL and TABLE in common.smk; resources come from the profiles.


# One job per task evaluates every main variant and baseline (study.seeds) at every
# N of evaluate.n_agents and writes the per-(variant, seed, N) files: each size is
# one VMAS batch of all of them (the seeds of a learned variant act in one stacked
# forward, greedy is played once), and process start and imports are paid once per
# task. One job per ablation variant does the same for its ablations.seeds.
# `swarmscale bench eval` times these jobs against the per-(task, variant) jobs of
# 31661be.
rule evaluate_main:
    input:
        main_policies,
    output:
        episodes=eval_task_outputs("episodes.parquet", MAIN_EVAL_VARIANTS, STUDY.seeds),
        positions=eval_task_outputs("positions.parquet", MAIN_EVAL_VARIANTS, STUDY.seeds),
        mcap=eval_task_outputs("trajectories.mcap", MAIN_EVAL_VARIANTS, STUDY.seeds),
    log:
        f"{RESULTS}/logs/evaluate/task={{task}}/main.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate/task={{task}}/main.tsv"
    params:
        jobs=main_eval_jobs,
        policies=main_policy_keys,
    threads: 1
    script:
        "../scripts/evaluate.py"


use rule evaluate_main as evaluate_ablation with:
    input:
        ablation_policies,
    output:
        episodes=eval_task_outputs("episodes.parquet", ["{variant}"], STUDY.ablation_seeds),
        positions=eval_task_outputs("positions.parquet", ["{variant}"], STUDY.ablation_seeds),
        mcap=eval_task_outputs("trajectories.mcap", ["{variant}"], STUDY.ablation_seeds),
    wildcard_constraints:
        variant=variant_pattern(STUDY.ablation_variants),
    log:
        f"{RESULTS}/logs/evaluate/task={{task}}/variant={{variant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate/task={{task}}/variant={{variant}}.tsv"
    params:
        jobs=ablation_eval_jobs,
        policies=ablation_policy_keys,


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
