# Zero-shot evaluation (paper Section 5.2, issue 4): every (task, variant, seed, N)
# job runs evaluate.episodes greedy, decentralised episodes in one VMAS batch
# and writes episodes.parquet (metrics per episode), positions.parquet (the
# first evaluate.record_episodes episodes) and trajectories.mcap (Foxglove).
# Baselines (random, greedy) have no checkpoint input. The aggregate rules
# concatenate the explicit lists of job outputs into results/tables/.
# Logic: swarmscale.evaluate, swarmscale.aggregate; columns: docs/METRICS.md.


def positions_targets():
    """positions.parquet of every evaluation job of the main variants (the paper: dgql)."""
    return [
        f"{eval_dir(t, v, s, n)}/positions.parquet"
        for t, v, s, n in STUDY.eval_jobs()
        if v in STUDY.variants
    ]


rule evaluate:
    input:
        policy=policy_input,
    output:
        episodes=f"{RESULTS}/eval/task={{task}}/variant={{variant}}/seed={{seed}}/n={{n}}/episodes.parquet",
        positions=f"{RESULTS}/eval/task={{task}}/variant={{variant}}/seed={{seed}}/n={{n}}/positions.parquet",
        mcap=f"{RESULTS}/eval/task={{task}}/variant={{variant}}/seed={{seed}}/n={{n}}/trajectories.mcap",
    log:
        f"{RESULTS}/logs/evaluate/task={{task}}/variant={{variant}}/seed={{seed}}/n={{n}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate/task={{task}}/variant={{variant}}/seed={{seed}}/n={{n}}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=15,
    script:
        "../scripts/evaluate.py"


rule aggregate_eval:
    input:
        eval_targets("episodes.parquet"),
    output:
        f"{RESULTS}/tables/eval.parquet",
    log:
        f"{RESULTS}/logs/aggregate/eval.log",
    params:
        table="eval",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    script:
        "../scripts/aggregate.py"


rule aggregate_train:
    input:
        train_targets("curve.parquet"),
    output:
        f"{RESULTS}/tables/train.parquet",
    log:
        f"{RESULTS}/logs/aggregate/train.log",
    params:
        table="train",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    script:
        "../scripts/aggregate.py"


rule aggregate_positions:
    input:
        positions_targets(),
    output:
        f"{RESULTS}/tables/positions.parquet",
    log:
        f"{RESULTS}/logs/aggregate/positions.log",
    params:
        table="positions",
    threads: 1
    resources:
        mem_mb=4000,
        runtime=15,
    script:
        "../scripts/aggregate.py"
