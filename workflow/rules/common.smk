# Shared Python of the rules: config validation, wildcard constraints, the
# output path patterns and named target-list helpers. Logic lives in
# src/swarmscale; this file only wires the validated config into paths.
# Parse time imports only torch-free modules (tests/workflow/test_parse_no_torch.py).

from snakemake.utils import validate

from swarmscale.analysis.figures.registry import FIGURE_NAMES
from swarmscale.config import BASELINES, ConfigError, StudyConfig, schema_path, validate_config
from swarmscale.toolchain import check_compiler

# 1. JSON Schema (snakemake's own report on errors), 2. the dataclasses. The
# schema is the installed package's copy (workflow/schemas/ links to it), so the
# workflow and the swarmscale it runs always agree on what a valid config is.
validate(config, str(schema_path()))
try:
    STUDY: StudyConfig = validate_config(config)
    STUDY.check_imports()  # a missing policy file of an imported variant is named here
except ConfigError as err:
    raise ValueError(f"config: {err}") from None
if STUDY.train.compile:
    check_compiler()  # a missing C++ compiler fails here, not in the first train job

RESULTS = STUDY.results  # every output lives under this directory (a profile can move it)

wildcard_constraints:
    task="|".join(STUDY.tasks),
    variant=r"[A-Za-z0-9_]+",
    seed=r"\d+",
    n=r"\d+",
    group=r"[A-Za-z0-9_]+",


# --- output path patterns: each written once, used by the rules' output: and the helpers.
# Braces are Snakemake wildcards; fill some with .format(task="{task}", ...).

TRAIN = RESULTS + "/train/task={task}/variant={variant}/seed={seed}"  # one training job
EVAL = RESULTS + "/eval/task={task}/variant={variant}/seed={seed}/n={n}"  # one evaluation job
TABLE = RESULTS + "/tables/{name}.parquet"  # one aggregated table
FIGURE = RESULTS + "/figures/{name}"  # one figure, without its .pdf/.png suffix
ABLATION = RESULTS + "/stats/ablation/group={group}"  # one ablation group's statistics
ABLATION_DIR = RESULTS + "/stats/ablation"  # (ablate.smk's; ABLATION is the group pattern)


def train_dir(task, variant, seed):
    """Directory of one training job's outputs."""
    return TRAIN.format(task=task, variant=variant, seed=seed)


def eval_dir(task, variant, seed, n):
    """Directory of one evaluation job's outputs."""
    return EVAL.format(task=task, variant=variant, seed=seed, n=n)


def train_targets(name="curve.parquet"):
    """The file `name` of every training job, in a fixed order (imported policies: none)."""
    return [f"{train_dir(t, v, s)}/{name}" for t, v, s in STUDY.train_jobs()]


def train_group_outputs(name, seeds):
    """The file `name` of every seed of a (task, variant) training job, in seed order."""
    return [f"{train_dir('{task}', '{variant}', s)}/{name}" for s in seeds]


def stacked_variants(names):
    """The trained variants among `names` whose seeds train together in one job (fixed N)."""
    return [v for v in names
            if not STUDY.is_imported(v) and STUDY.resolve(v)[1].n_agents_range is None]


def per_seed_variants():
    """Trained variants with scale-aware training (N drawn per seed): one job per seed."""
    names = [*STUDY.variants, *STUDY.ablation_variants]
    return [v for v in names
            if not STUDY.is_imported(v) and STUDY.resolve(v)[1].n_agents_range is not None]


def import_sources(wildcards):
    """The files an imported (task, variant) reads, in study.seeds order (import.smk)."""
    return [str(STUDY.import_source(wildcards.task, s)) for s in STUDY.seeds]


def train_rule(variant):
    """The rule that writes a variant's policy.pt files (trains or imports them)."""
    if STUDY.is_imported(variant):
        return "import_policy"
    if variant in per_seed_variants():
        return "train_seed"
    return "train" if variant in STUDY.variants else "train_ablation"


def wildcard_seed(wildcards):
    """The one seed of a per-seed training job, as the seeds list the train script reads."""
    return [int(wildcards.seed)]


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


MAIN_EVAL_VARIANTS = [*STUDY.variants, *STUDY.baselines]  # evaluated together, per task


def eval_task_jobs(variants, seeds):
    """The (variant, seed, N) triples one evaluation job covers, in output order."""
    return [(v, s, n) for v in variants for s in seeds for n in STUDY.evaluate.n_agents]


def eval_task_outputs(name, variants, seeds):
    """The file `name` of every (variant, seed, N) of an evaluation job of task {task}."""
    return [f"{eval_dir('{task}', v, s, n)}/{name}" for v, s, n in eval_task_jobs(variants, seeds)]


def main_eval_jobs(wildcards):
    """The (variant, seed, N) of a task's main evaluation job: main variants and baselines."""
    return eval_task_jobs(MAIN_EVAL_VARIANTS, STUDY.seeds)


def ablation_eval_jobs(wildcards):
    """The (variant, seed, N) of an ablation variant's evaluation job (ablations.seeds)."""
    return eval_task_jobs([wildcards.variant], STUDY.ablation_seeds)


def eval_policy_keys(variants, seeds):
    """The (variant, seed) of every checkpoint an evaluation job reads, in input order."""
    return [(v, s) for v in variants if not is_baseline(v) for s in seeds]


def main_policy_keys(wildcards):
    """The (variant, seed) of the main evaluation job's checkpoints (learned main variants)."""
    return eval_policy_keys(MAIN_EVAL_VARIANTS, STUDY.seeds)


def ablation_policy_keys(wildcards):
    """The (variant, seed) of an ablation variant's checkpoints."""
    return eval_policy_keys([wildcards.variant], STUDY.ablation_seeds)


def main_policies(wildcards):
    """Checkpoints of a task's main evaluation job (every learned main variant, study.seeds)."""
    return [f"{train_dir(wildcards.task, v, s)}/policy.pt" for v, s in main_policy_keys(wildcards)]


def ablation_policies(wildcards):
    """Checkpoints of an ablation variant's evaluation job (ablations.seeds)."""
    return [f"{train_dir(wildcards.task, v, s)}/policy.pt"
            for v, s in ablation_policy_keys(wildcards)]


def variant_pattern(names):
    """A wildcard constraint matching exactly these variant names (nothing if empty)."""
    return "|".join(names) if names else "(?!)"


# --- evaluate.smk

def positions_targets():
    """positions.parquet of every evaluation job of the main variants (the paper: dgql)."""
    return [
        f"{eval_dir(t, v, s, n)}/positions.parquet"
        for t, v, s, n in STUDY.eval_jobs()
        if v in STUDY.variants
    ]


# --- ablate.smk

def ablation_targets():
    """Outputs of every enabled ablation group (empty when ablations.run is empty)."""
    out = []
    for group in STUDY.ablation_groups:
        out += [
            *ablation_files(group),
            *figure_files(f"ablation_{group}"),
        ]
    return out


def ablation_files(group="{group}"):
    """The statistics files of one ablation group (the wildcard pattern by default)."""
    base = ABLATION.format(group=group)
    return [f"{base}/{name}" for name in ("comparisons.parquet", "degradation.parquet",
                                          "summary.html")]


def group_variants(wildcards):
    """The variants an ablation group compares."""
    return list(STUDY.ablation_groups[wildcards.group])


# --- report.smk

TABLES = {name: TABLE.format(name=name) for name in ("train", "eval", "positions", "bench")}
# Rules that write the tables (listed in MANIFEST.tsv as their producers).
TABLE_RULES = {"train": "aggregate_train", "eval": "aggregate_eval",
               "positions": "aggregate_positions", "bench": "aggregate_bench"}
REPORT_TEXT = {
    "claims_rst": f"{RESULTS}/report/claims.rst",
    "claims_md": f"{RESULTS}/stats/claims.md",
    "claims_html": f"{RESULTS}/report/claims.html",
    "provenance": f"{RESULTS}/report/provenance.rst",
}
CAPTION_FACTS = [f"{RESULTS}/report/captions/{name}.rst" for name in FIGURE_NAMES]
SENSITIVITY_TABLE = f"{RESULTS}/stats/sensitivity.parquet"
SENSITIVITY_RST = f"{RESULTS}/report/sensitivity.rst"
SUMMARY_TABLE = TABLE.format(name="protocol")
SUMMARY_RST = f"{RESULTS}/report/protocol.rst"
SUMMARY_VARIANTS = [*STUDY.variants, *STUDY.baselines]
CLAIMS = f"{RESULTS}/stats/claims.parquet"
CLAIMS_DETAIL = f"{RESULTS}/stats/claims_detail.parquet"
MANIFEST = f"{RESULTS}/MANIFEST.tsv"
ARCHIVE = f"{RESULTS}/archive/swarmscale-artefacts.tar.gz"


def figure_files(name="{name}"):
    """The PDF and PNG of one figure."""
    return [f"{FIGURE.format(name=name)}.{ext}" for ext in ("pdf", "png")]


RESOLVED_CONFIG = f"{RESULTS}/config.resolved.json"


def manifest_entries():
    """Every artefact MANIFEST.tsv lists (and the archive bundles), mapped to its rule.

    Per-episode MCAP trajectories are not listed: they are large, and the
    tables hold every metric computed from them.
    """
    entries = {path: TABLE_RULES[name] for name, path in TABLES.items()}
    for t, v, s in STUDY.policy_jobs():
        names = ("policy.pt",) if STUDY.is_imported(v) else ("policy.pt", "curve.parquet")
        for name in names:
            entries[f"{train_dir(t, v, s)}/{name}"] = train_rule(v)
    entries.update({path: "ablation_group" for path in ablation_targets()})
    entries[RESOLVED_CONFIG] = "resolved_config"
    entries.update({SUMMARY_TABLE: "summary_table", SUMMARY_RST: "summary_table"})
    entries.update({SENSITIVITY_TABLE: "verdict_sensitivity",
                    SENSITIVITY_RST: "verdict_sensitivity"})
    entries.update({CLAIMS: "stats_claims", CLAIMS_DETAIL: "stats_claims"})
    for name in FIGURE_NAMES:
        entries.update({path: f"figure_{name}" for path in figure_files(name)})
    entries.update({path: "report_text" for path in [*REPORT_TEXT.values(), *CAPTION_FACTS]})
    return entries


def report_targets():
    """Final targets of the report stage (for rule all)."""
    return [CLAIMS, *[f for name in FIGURE_NAMES for f in figure_files(name)], MANIFEST, ARCHIVE]
