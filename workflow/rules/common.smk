# Shared Python of the rules: config validation, wildcard constraints and
# named target-list helpers. Logic lives in src/swarmscale; this file only
# wires the validated config into paths.

from snakemake.utils import validate

from swarmscale.config import BASELINES, ConfigError, StudyConfig, schema_path, validate_config

# 1. JSON Schema (snakemake's own report on errors), 2. the dataclasses. The
# schema is the installed package's copy (workflow/schemas/ links to it), so the
# workflow and the swarmscale it runs always agree on what a valid config is.
validate(config, str(schema_path()))
try:
    STUDY: StudyConfig = validate_config(config)
except ConfigError as err:
    raise ValueError(f"config: {err}") from None

RESULTS = "results"

wildcard_constraints:
    task="|".join(STUDY.tasks),
    variant=r"[A-Za-z0-9_]+",
    seed=r"\d+",
    n=r"\d+",
    group=r"[A-Za-z0-9_]+",


def train_dir(task, variant, seed):
    """Directory of one training job's outputs."""
    return f"{RESULTS}/train/task={task}/variant={variant}/seed={seed}"


def eval_dir(task, variant, seed, n):
    """Directory of one evaluation job's outputs."""
    return f"{RESULTS}/eval/task={task}/variant={variant}/seed={seed}/n={n}"


def train_targets(name="curve.parquet"):
    """The file `name` of every training job, in a fixed order."""
    return [f"{train_dir(t, v, s)}/{name}" for t, v, s in STUDY.train_jobs()]


def eval_targets(name="episodes.parquet"):
    """The file `name` of every evaluation job (learned variants and baselines)."""
    return [f"{eval_dir(t, v, s, n)}/{name}" for t, v, s, n in STUDY.eval_jobs()]


def is_baseline(variant):
    """Whether a variant name is a non-learned baseline (no checkpoint)."""
    return variant in BASELINES


def policy_input(wildcards):
    """The checkpoint an evaluation job reads; none for baselines."""
    if is_baseline(wildcards.variant):
        return []
    return f"{train_dir(wildcards.task, wildcards.variant, wildcards.seed)}/policy.pt"


def eval_group_jobs(seeds):
    """The (seed, N) pairs one grouped evaluation job covers, in output order."""
    return [(s, n) for s in seeds for n in STUDY.evaluate.n_agents]


def eval_group_outputs(name, seeds):
    """The file `name` of every (seed, N) of a (task, variant) evaluation job."""
    return [
        f"{RESULTS}/eval/task={{task}}/variant={{variant}}/seed={s}/n={n}/{name}"
        for s, n in eval_group_jobs(seeds)
    ]


def eval_group_policies(wildcards, seeds):
    """The checkpoints of a (task, variant) evaluation job, in seed order; none for baselines."""
    if is_baseline(wildcards.variant):
        return []
    return [f"{train_dir(wildcards.task, wildcards.variant, s)}/policy.pt" for s in seeds]


def main_policies(wildcards):
    """Checkpoints of a main variant's evaluation job (study.seeds)."""
    return eval_group_policies(wildcards, STUDY.seeds)


def ablation_policies(wildcards):
    """Checkpoints of an ablation variant's evaluation job (ablations.seeds)."""
    return eval_group_policies(wildcards, STUDY.ablation_seeds)


def variant_pattern(names):
    """A wildcard constraint matching exactly these variant names (nothing if empty)."""
    return "|".join(names) if names else "(?!)"
