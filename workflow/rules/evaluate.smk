# Zero-shot evaluation (paper Section 5.2, issue 4): every (task, variant, seed)
# job runs, at every N, evaluate.episodes greedy, decentralised episodes in one VMAS batch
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


def size_outputs(name):
    """One file per evaluated swarm size N of an evaluation job (wildcards kept)."""
    return [
        f"{RESULTS}/eval/task={{task}}/variant={{variant}}/seed={{seed}}/n={n}/{name}"
        for n in STUDY.evaluate.n_agents
    ]


# One job per (task, variant, seed) evaluates every N of evaluate.n_agents and
# writes the per-N files: a one-size job would pay ~5 s of process start and
# imports for ~1 s of simulation (see `swarmscale bench eval`), 2142 times over.
rule evaluate:
    input:
        policy=policy_input,
    output:
        episodes=size_outputs("episodes.parquet"),
        positions=size_outputs("positions.parquet"),
        mcap=size_outputs("trajectories.mcap"),
    log:
        f"{RESULTS}/logs/evaluate/task={{task}}/variant={{variant}}/seed={{seed}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/evaluate/task={{task}}/variant={{variant}}/seed={{seed}}.tsv"
    params:
        sizes=list(STUDY.evaluate.n_agents),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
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
