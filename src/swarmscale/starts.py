"""The authors' test start centres, replayed by ``evaluate.starts: authors``.

The authors' test scripts play 8 episodes per (model seed, N) from one
environment seed (6967) whose start stream does not depend on N or on the model:
8 swarm centres per task, the same at every N. The package ships them as
``swarmscale/data/authors_test_starts.csv`` (``task,episode,x,y``; its header
comment gives the provenance), so a fresh clone needs nothing outside the
repository. The values are float32 numbers written with 9 significant digits,
which round-trip float32 exactly: :func:`authors_test_starts` returns them as
Python floats, and ``numpy.float32(x)`` (or a float32 tensor) is the authors'
value bit for bit.

This module imports neither torch nor numpy (config validation uses it).
"""

from __future__ import annotations

import csv
import functools
from importlib import resources

AUTHORS_STARTS_FILE = "data/authors_test_starts.csv"
"""Package-relative path of the table."""
AUTHORS_ENV_SEED = 6967
"""The environment seed of the authors' test scripts, which drew these centres."""

__all__ = ["AUTHORS_ENV_SEED", "AUTHORS_STARTS_FILE", "authors_test_episodes",
           "authors_test_starts", "read_starts"]


def read_starts(lines) -> dict[str, list[tuple[float, float]]]:
    """Parse ``task,episode,x,y`` rows (``#`` lines are comments) into centres per task.

    Args:
        lines: The file's lines.

    Returns:
        task -> ``[(x, y), ...]`` in episode order 0, 1, ...

    Raises:
        ValueError: On a bad header, a non-numeric value, or episodes that are not
            0..E-1 for a task.
    """
    rows = csv.reader(line for line in lines if line.strip() and not line.startswith("#"))
    header = next(rows, None)
    if header != ["task", "episode", "x", "y"]:
        raise ValueError(f"starts: expected the header task,episode,x,y, got {header}")
    out: dict[str, dict[int, tuple[float, float]]] = {}
    for row in rows:
        try:
            task, episode, x, y = row[0], int(row[1]), float(row[2]), float(row[3])
        except (ValueError, IndexError):
            raise ValueError(f"starts: bad row {row}") from None
        out.setdefault(task, {})[episode] = (x, y)
    for task, eps in out.items():
        if sorted(eps) != list(range(len(eps))):
            raise ValueError(f"starts: episodes of {task} are {sorted(eps)}, expected 0..E-1")
    return {task: [eps[e] for e in range(len(eps))] for task, eps in out.items()}


@functools.cache
def authors_test_starts() -> dict[str, list[tuple[float, float]]]:
    """The packaged table: task -> the authors' 8 start centres ``(x, y)`` in episode order."""
    text = (resources.files("swarmscale") / AUTHORS_STARTS_FILE).read_text(encoding="utf-8")
    return read_starts(text.splitlines())


def authors_test_episodes() -> int:
    """Episodes the table holds for every task (the fewest over tasks)."""
    return min(len(v) for v in authors_test_starts().values())
