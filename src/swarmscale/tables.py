"""Tables on disk: every column of every table the DAG writes, and how a file appears.

Each table has a typed :class:`pyarrow.Schema` whose fields carry their
definition and unit in the field metadata (``description``, ``unit``).
``docs/METRICS.md`` is the human-readable glossary of the same fields;
``tests/test_tables.py`` checks the two against each other both ways, and
``python -m swarmscale.tables`` prints the glossary tables from the code.

Every file the DAG writes appears under its final name only when complete:
:func:`atomic_path` yields a temporary sibling and renames it into place on
success, so a killed job never leaves a file that looks finished. The Parquet
writers (:func:`write_table` for a schema'd table, :func:`write_parquet` for
the statistics tables) carry provenance (:func:`provenance`) in the file's
key-value metadata under ``swarmscale.*`` keys.

Tables:

* :data:`EVAL_SCHEMA`: one row per evaluation episode
  (``results/eval/.../episodes.parquet``, ``results/tables/eval.parquet``).
* :data:`TRAIN_SCHEMA`: one row per training episode
  (``results/train/.../curve.parquet``, ``results/tables/train.parquet``).
* :data:`POSITIONS_SCHEMA`: one row per (episode, step, agent) of the recorded
  evaluation episodes (``results/eval/.../positions.parquet``,
  ``results/tables/positions.parquet``).

Baseline rows (``variant`` random or greedy) carry ``k``, ``layers`` and
``n_train`` of the study's default model and training config, so that they
fall into the same groups as the paper policy, and ``aggregator = "none"``:
a baseline exchanges no messages.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import subprocess
from collections.abc import Iterable, Iterator, Mapping, Sequence
from functools import cache, lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

__all__ = [
    "EVAL_SCHEMA",
    "TRAIN_SCHEMA",
    "POSITIONS_SCHEMA",
    "SCHEMAS",
    "PACKAGES",
    "SchemaError",
    "atomic_path",
    "describe",
    "glossary_markdown",
    "check_columns",
    "to_table",
    "write_table",
    "write_parquet",
    "write_text",
    "read_metadata",
    "n_train_of",
    "provenance",
    "package_versions",
    "sha256_file",
    "git_commit",
]


# --------------------------------------------------------------------------- writing atomically


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary sibling of ``path``; rename it to ``path`` when the block succeeds.

    The parent directory is created. The sibling (``.<name>.tmp<pid>``) lives
    in the same directory, so :func:`os.replace` is an atomic rename; if the
    block raises, the sibling is removed and ``path`` is left as it was.

    Args:
        path: The final destination.

    Yields:
        The temporary path to write to.

    Example:
        >>> with atomic_path("results/x.txt") as tmp:  # doctest: +SKIP
        ...     tmp.write_text("done")

    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` through :func:`atomic_path`.

    Returns:
        The destination path.

    """
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- schemas


def _field(name: str, type_: pa.DataType, unit: str, description: str) -> pa.Field:
    return pa.field(
        name, type_, nullable=True, metadata={"description": description, "unit": unit}
    )


_RUN_IDENTITY = [
    _field("task", pa.string(), "-", "Task name: go_to_position or obstacle_avoidance."),
    _field("variant", pa.string(), "-",
           "Policy variant: a key of `variants` (dgql = the paper policy) or a baseline "
           "(random, greedy)."),
    _field("seed", pa.int64(), "-",
           "Training seed of the policy (baselines: the main seed whose files the row is in; it "
           "seeds the random baseline; greedy is played once and its rows repeat under every "
           "main seed)."),
    _field("k", pa.int64(), "neighbours",
           "Neighbours per agent in the k-NN communication graph (baselines: the default "
           "model's k, unused)."),
    _field("layers", pa.int64(), "-",
           "Message-passing layers K of the policy (baselines: the default model's, unused)."),
    _field("aggregator", pa.string(), "-",
           "Message-passing layer of the policy (gat, gcn, sage, mean, max, sum, none); "
           "baselines: none."),
    _field("n_train", pa.int64(), "agents",
           "Training swarm size N_train of the policy (baselines: the default training size)."),
]

EVAL_SCHEMA = pa.schema(
    _RUN_IDENTITY
    + [
        _field("n_agents", pa.int64(), "agents", "Evaluation swarm size N."),
        _field("episode", pa.int64(), "-", "Evaluation episode index e within the job, 0-based."),
        _field("episode_seed", pa.int64(), "-",
               "Seed of the episode's start state: evaluate.seed + e (the same for every "
               "variant, seed and swarm size N at a given task and e); null with "
               "evaluate.starts: authors (the start is the authors' test centre e)."),
        _field("start_x", pa.float64(), "m",
               "x of the swarm's start centre (the N-agent grid is laid around it); a function "
               "of the task and episode_seed only (or the authors' centre e), so one value per "
               "(task, episode) at every N."),
        _field("start_y", pa.float64(), "m",
               "y of the swarm's start centre; one value per (task, episode) at every N."),
        _field("terminal_distance", pa.float64(), "m",
               "Mean over agents of the distance to the goal after the last step, "
               "(1/N) sum_i ‖p_i^T - g‖ (Section 5.2)."),
        _field("initial_distance", pa.float64(), "m",
               "Mean over agents of the distance to the goal at the start state, "
               "(1/N) sum_i ‖p_i^0 - g‖."),
        _field("return", pa.float64(), "reward",
               "Collective return: the task reward (Eq. 16/17) summed over agents and steps "
               "t = 1..T."),
        _field("obstacle_collisions", pa.float64(), "agent-steps",
               "Paper's collision count: pairs (i, t), t = 1..T, with ‖p_i^t - o‖ <= R "
               "(Section 5.2); NaN for tasks without obstacle."),
        _field("obstacle_contacts", pa.float64(), "agent-steps",
               "Pairs (i, t), t = 1..T, with ‖p_i^t - o‖ <= R + agent_radius + "
               "contact_margin (touching the solid obstacle); NaN for tasks without obstacle."),
        _field("frac_in_goal", pa.float64(), "fraction",
               "Fraction of agents within evaluate.goal_radius of the goal after the last step."),
        _field("time_to_threshold", pa.float64(), "steps",
               "First step t in 0..T at which the mean goal distance is below "
               "evaluate.distance_threshold; NaN if it never is."),
        _field("path_length", pa.float64(), "m",
               "Mean over agents of the travelled distance, sum_t ‖p_i^t - p_i^(t-1)‖, "
               "t = 1..T."),
        _field("agent_contacts", pa.int64(), "pair-steps",
               "Triples (i < j, t), t = 1..T, with ‖p_i^t - p_j^t‖ <= 2 agent_radius + "
               "contact_margin."),
        _field("min_separation", pa.float64(), "m",
               "Minimum over t = 1..T and pairs i < j of the centre distance ‖p_i^t - p_j^t‖."),
        _field("mean_min_obstacle_distance", pa.float64(), "m",
               "Mean over agents of the closest centre distance to the obstacle, "
               "min_t ‖p_i^t - o‖, t = 1..T; NaN for tasks without obstacle."),
        _field("dispersion", pa.float64(), "m",
               "Mean distance of the agents to the swarm centroid after the last step."),
        _field("obstacle_hits", pa.float64(), "agent-steps",
               "The authors' hit count: pairs (i, t), t = 1..T, with ‖p_i^t - o‖ <= "
               "evaluate.hit_radius; NaN for tasks without obstacle."),
        _field("first_step_distance", pa.float64(), "m",
               "Mean over agents of the distance to the goal after the first step, "
               "(1/N) sum_i ‖p_i^1 - g‖: the authors' \"beginning\" distance."),
    ]
)
"""One row per evaluation episode."""

TRAIN_SCHEMA = pa.schema(
    _RUN_IDENTITY
    + [
        _field("episode", pa.int64(), "-", "Training episode index, 0-based."),
        _field("collective_return", pa.float64(), "reward",
               "Reward summed over agents and steps of the training episode (with exploration)."),
        _field("td_loss", pa.float64(), "reward^2",
               "Mean TD loss (the loss minimised by swarmscale.learn.train) over the gradient "
               "steps taken while the episode's batch of train.num_envs concurrent episodes was "
               "collected: one value shared by the episodes of that batch, not a per-episode "
               "value; NaN before learning starts."),
        _field("epsilon", pa.float64(), "probability",
               "Exploration rate of the episode, max(eps_min, eps_start exp(-eps_decay e))."),
        _field("env_steps", pa.int64(), "steps",
               "Cumulative environment steps (swarm transitions) at the end of the episode."),
        _field("grad_steps", pa.int64(), "steps",
               "Cumulative gradient steps at the end of the episode."),
        _field("wall_seconds", pa.float64(), "s",
               "Wall-clock seconds since the start of training at the end of the episode."),
        _field("val_return", pa.float64(), "reward",
               "Mean greedy validation return (fixed validation seeds) after this episode; NaN "
               "where no validation ran."),
    ]
)
"""One row per training episode (written by :mod:`swarmscale.learn.train`)."""

POSITIONS_SCHEMA = pa.schema(
    [
        _RUN_IDENTITY[0],
        _RUN_IDENTITY[1],
        _RUN_IDENTITY[2],
        _field("n_agents", pa.int64(), "agents", "Evaluation swarm size N."),
        _field("episode", pa.int64(), "-", "Evaluation episode index e within the job, 0-based."),
        _field("step", pa.int32(), "steps", "Step t in 0..T (0 = the start state)."),
        _field("agent", pa.int32(), "-", "Agent index i in 0..N-1."),
        _field("x", pa.float32(), "m", "Agent centre x coordinate p_i^t[0]."),
        _field("y", pa.float32(), "m", "Agent centre y coordinate p_i^t[1]."),
    ]
)
"""One row per (episode, step, agent) of the first ``evaluate.record_episodes`` episodes."""

SCHEMAS: dict[str, pa.Schema] = {
    "eval": EVAL_SCHEMA,
    "train": TRAIN_SCHEMA,
    "positions": POSITIONS_SCHEMA,
}
"""Table name -> schema (the glossary's section names)."""


class SchemaError(ValueError):
    """A table does not have the columns or types of its schema."""


def describe(schema: pa.Schema) -> list[dict[str, str]]:
    """The glossary rows of a schema: name, type, unit, definition.

    Returns:
        One dict per field, in schema order.
    """
    rows = []
    for f in schema:
        meta = {k.decode(): v.decode() for k, v in (f.metadata or {}).items()}
        rows.append(
            {"name": f.name, "type": str(f.type), "unit": meta["unit"],
             "definition": meta["description"]}
        )
    return rows


def glossary_markdown() -> str:
    """The glossary tables of every schema as Markdown (the body of ``docs/METRICS.md``)."""
    out = []
    for name, schema in SCHEMAS.items():
        out.append(f"## {name}\n")
        out.append("| name | type | unit | definition |")
        out.append("| --- | --- | --- | --- |")
        for row in describe(schema):
            out.append(f"| `{row['name']}` | {row['type']} | {row['unit']} | {row['definition']} |")
        out.append("")
    return "\n".join(out)


def check_columns(names: Sequence[str], schema: pa.Schema, where: str) -> None:
    """Raise :class:`SchemaError` unless ``names`` are exactly the schema's fields.

    Args:
        names: Column names found.
        schema: Expected schema.
        where: What the columns belong to (a file name), for the message.
    """
    missing = [n for n in schema.names if n not in names]
    extra = [n for n in names if n not in schema.names]
    if missing or extra:
        raise SchemaError(f"{where}: missing columns {missing}, unexpected columns {extra}")


def to_table(data: pd.DataFrame | pa.Table, schema: pa.Schema, where: str = "table") -> pa.Table:
    """Conform rows to a schema: exact column set, schema order, safe casts.

    Args:
        data: The rows.
        schema: Target schema (its field metadata travels with the result).
        where: Name for error messages.

    Raises:
        SchemaError: On missing or extra columns or an unsafe cast.
    """
    names = list(data.columns) if isinstance(data, pd.DataFrame) else data.column_names
    check_columns(names, schema, where)
    if isinstance(data, pd.DataFrame):
        data = pa.Table.from_pandas(data[schema.names], preserve_index=False)
    data = data.select(schema.names).replace_schema_metadata(None)
    try:
        return data.cast(schema, safe=True)
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError) as err:
        raise SchemaError(f"{where}: cannot cast to the schema: {err}") from None


def write_table(
    data: pd.DataFrame | pa.Table,
    path: str | Path,
    schema: pa.Schema,
    meta: Mapping[str, str] | None = None,
) -> Path:
    """Conform ``data`` to ``schema`` and write it atomically with ``meta``.

    Like :func:`write_parquet`, but the file's Arrow schema is
    exactly ``schema`` (types and per-field descriptions), independent of how
    pandas would infer it.

    Args:
        data: The rows.
        path: Destination (parent directories are created).
        schema: Target schema.
        meta: String key-values for the file metadata (usually :func:`provenance`).
    """
    path = Path(path)
    return _write_arrow(to_table(data, schema, where=str(path)), path, meta)


def _write_arrow(table: pa.Table, path: Path, meta: Mapping[str, str] | None) -> Path:
    merged = dict(table.schema.metadata or {})
    merged.update({k.encode(): str(v).encode() for k, v in (meta or {}).items()})
    table = table.replace_schema_metadata(merged)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")
    return path


def write_parquet(
    df: pd.DataFrame, path: str | Path, meta: Mapping[str, str] | None = None
) -> Path:
    """Write ``df`` to ``path`` atomically with ``meta`` in the file's key-value metadata.

    The Arrow schema is pandas' inference; tables with a schema here use
    :func:`write_table` instead.

    Args:
        df: The rows (index is dropped).
        path: Destination; parent directories are created.
        meta: String key-values, usually from :func:`provenance`.

    Returns:
        The destination path.
    """
    return _write_arrow(pa.Table.from_pandas(df, preserve_index=False), Path(path), meta)


def read_metadata(path: str | Path) -> dict[str, str]:
    """The ``swarmscale.*`` key-value metadata of a Parquet file."""
    raw = pq.read_schema(path).metadata or {}
    return {
        k.decode(): v.decode() for k, v in raw.items() if k.decode().startswith("swarmscale.")
    }


def n_train_of(tables: Mapping[str, pd.DataFrame | None],
               names: Sequence[str] = ("eval", "train")) -> int:
    """N_train of the rows: the most common ``n_train`` of the first of ``names`` that has one.

    Args:
        tables: ``{table name: rows}``.
        names: Tables to look in, in order.

    Raises:
        ValueError: If none of them has an ``n_train`` value (pass N_train explicitly).

    """
    for name in names:
        df = tables.get(name)
        if df is not None and "n_train" in df.columns and df["n_train"].notna().any():
            return int(df["n_train"].dropna().mode().iloc[0])
    raise ValueError(f"n_train: no n_train column with values in the {', '.join(names)} "
                     "tables; pass the training swarm size explicitly")


# --------------------------------------------------------------------------- provenance


PACKAGES = (
    "swarmscale", "torch", "torch-geometric", "vmas", "numpy", "pandas", "pyarrow", "scipy",
    "statsmodels", "matplotlib", "seaborn", "mcap", "snakemake",
)
"""Packages whose versions every artefact records."""


def package_versions(packages: Iterable[str] = PACKAGES) -> dict[str, str]:
    """Installed versions of ``packages`` (``"not installed"`` when absent).

    Looked up once per process and list of packages: ``importlib.metadata``
    parses each package's METADATA file on every call (about 2 ms per
    package), and an evaluation job stamps two artefacts per (seed, N), 272 in
    a paper job -- 15 % of a baseline's evaluation job before this cache.
    Installed versions do not change while a job runs.
    """
    return dict(_versions(tuple(packages)))


@cache
def _versions(packages: tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    out = []
    for name in packages:
        try:
            out.append((name, metadata.version(name)))
        except metadata.PackageNotFoundError:
            out.append((name, "not installed"))
    return tuple(out)


def sha256_file(path: str | Path, chunk: int = 1 << 20) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while block := fh.read(chunk):
            h.update(block)
    return h.hexdigest()


@lru_cache(maxsize=1)
def git_commit() -> str:
    """The checkout's HEAD commit, or ``"unknown"`` outside a git work tree."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
            cwd=Path(__file__).resolve().parent,
        )
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(config: Mapping[str, Any] | None = None, **extra: Any) -> dict[str, str]:
    """Provenance key-values: config (JSON) and its hash, versions, commit, host.

    Values are strings (Parquet key-value metadata); ``extra`` is JSON-encoded
    unless it is already a string.
    """
    from swarmscale.config import config_hash

    meta = {
        "swarmscale.versions": json.dumps(package_versions(), sort_keys=True),
        "swarmscale.git_commit": git_commit(),
        "swarmscale.python": platform.python_version(),
    }
    if config is not None:
        meta["swarmscale.config"] = json.dumps(config, sort_keys=True, default=list)
        meta["swarmscale.config_hash"] = config_hash(config)
    for key, value in extra.items():
        meta[f"swarmscale.{key}"] = value if isinstance(value, str) else json.dumps(value)
    return meta


if __name__ == "__main__":
    print(glossary_markdown())
