"""Parquet tables with provenance, written atomically.

Every table the DAG writes goes through :func:`write_parquet`: the rows carry
their identity columns (the caller's job), the file carries provenance in its
key-value metadata under ``swarmscale.*`` keys, and the file appears under its
final name only when complete (written to a temporary sibling, then renamed),
so a killed job never leaves a table that looks finished.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
from collections.abc import Iterable, Mapping
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

PACKAGES = (
    "swarmscale", "torch", "torch-geometric", "vmas", "numpy", "pandas", "pyarrow", "scipy",
    "statsmodels", "matplotlib", "seaborn", "mcap", "snakemake",
)
"""Packages whose versions every artefact records."""


def package_versions(packages: Iterable[str] = PACKAGES) -> dict[str, str]:
    """Installed versions of ``packages`` (``"not installed"`` when absent)."""
    out = {}
    for name in packages:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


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


def write_parquet(
    df: pd.DataFrame, path: str | Path, meta: Mapping[str, str] | None = None
) -> Path:
    """Write ``df`` to ``path`` atomically with ``meta`` in the file's key-value metadata.

    Args:
        df: The rows (index is dropped).
        path: Destination; parent directories are created.
        meta: String key-values, usually from :func:`provenance`.

    Returns:
        The destination path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pandas(df, preserve_index=False)
    merged = dict(table.schema.metadata or {})
    merged.update({k.encode(): str(v).encode() for k, v in (meta or {}).items()})
    table = table.replace_schema_metadata(merged)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    pq.write_table(table, tmp, compression="zstd")
    os.replace(tmp, path)
    return path


def read_metadata(path: str | Path) -> dict[str, str]:
    """The ``swarmscale.*`` key-value metadata of a Parquet file."""
    raw = pq.read_schema(path).metadata or {}
    return {
        k.decode(): v.decode() for k, v in raw.items() if k.decode().startswith("swarmscale.")
    }
