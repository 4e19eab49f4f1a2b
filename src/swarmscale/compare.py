"""Value-level comparison of the study's result tables between two runs.

Two runs of the same config and seeds must give identical Parquet values
(DESIGN.md, reliability rules), wherever they ran: locally, on Slurm, or
resumed after a kill. Wall-clock columns and the files' key-value metadata
(provenance: config hash, package version, git commit, timestamps) are allowed
to differ and are ignored here.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

__all__ = ["DEFAULT_IGNORED_COLUMNS", "find_table", "frames_equal", "tables_equal"]

#: Columns that measure time or the machine rather than the study. Columns whose
#: name starts with ``wall_`` are ignored as well.
DEFAULT_IGNORED_COLUMNS: frozenset[str] = frozenset(
    {
        "wall_seconds",
        "wall_time",
        "wall_time_s",
        "elapsed_seconds",
        "elapsed_s",
        "timestamp",
        "created_at",
        "hostname",
        "host",
        "pid",
    }
)

_WALL_PREFIX = re.compile(r"^wall_")
_MAX_EXAMPLES = 3


def find_table(directory: str | Path, table: str) -> Path | None:
    """Locate ``<table>.parquet`` below a run directory.

    Tries, in order, ``<dir>/results/tables/``, ``<dir>/tables/`` and ``<dir>/``,
    so that ``directory`` may be a Snakemake working directory, its
    ``results/`` folder, or the tables folder itself.

    Args:
        directory: Working directory, results directory or tables directory.
        table: Table name without extension, e.g. ``"train"``.

    Returns:
        The first existing path, or ``None`` when none exists.

    """
    root = Path(directory)
    for candidate in (
        root / "results" / "tables" / f"{table}.parquet",
        root / "tables" / f"{table}.parquet",
        root / f"{table}.parquet",
    ):
        if candidate.is_file():
            return candidate
    return None


def _is_ignored(column: str, ignored: frozenset[str]) -> bool:
    return column in ignored or bool(_WALL_PREFIX.match(column))


def _cell_equal(a: object, b: object) -> bool:
    """Compare two cells exactly; NaN equals NaN, arrays compare element-wise."""
    if isinstance(a, np.ndarray | list | tuple) or isinstance(b, np.ndarray | list | tuple):
        a_arr, b_arr = np.asarray(a), np.asarray(b)
        if a_arr.shape != b_arr.shape:
            return False
        if a_arr.dtype.kind in "fc" and b_arr.dtype.kind in "fc":
            return bool(np.array_equal(a_arr, b_arr, equal_nan=True))
        return all(_cell_equal(x, y) for x, y in zip(a_arr.ravel(), b_arr.ravel(), strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_cell_equal(a[k], b[k]) for k in a)
    a_missing = a is None or a is pd.NA or (isinstance(a, float) and math.isnan(a))
    b_missing = b is None or b is pd.NA or (isinstance(b, float) and math.isnan(b))
    if a_missing or b_missing:
        return a_missing and b_missing
    return bool(a == b)


def _column_mismatches(a: pd.Series, b: pd.Series) -> np.ndarray:
    """Return a boolean mask of rows where the two columns differ."""
    if pd.api.types.is_numeric_dtype(a) and pd.api.types.is_numeric_dtype(b):
        a_val, b_val = a.to_numpy(), b.to_numpy()
        both_nan = pd.isna(a_val) & pd.isna(b_val)
        with np.errstate(invalid="ignore"):
            equal = (a_val == b_val) | both_nan
        return ~np.asarray(equal, dtype=bool)
    return np.array(
        [not _cell_equal(x, y) for x, y in zip(a.tolist(), b.tolist(), strict=True)],
        dtype=bool,
    )


def _sorted(frame: pd.DataFrame) -> pd.DataFrame:
    """Sort rows by every column that sorts, so row order does not matter."""
    keys = [
        c
        for c in frame.columns
        if pd.api.types.is_numeric_dtype(frame[c])
        or pd.api.types.is_string_dtype(frame[c])
        or pd.api.types.is_bool_dtype(frame[c])
        or isinstance(frame[c].dtype, pd.CategoricalDtype)
    ]
    if not keys:
        return frame.reset_index(drop=True)
    try:
        return frame.sort_values(keys, kind="mergesort", na_position="last").reset_index(drop=True)
    except TypeError:
        # Mixed types inside an object column: keep the written order.
        return frame.reset_index(drop=True)


def frames_equal(
    a: pd.DataFrame,
    b: pd.DataFrame,
    name: str = "table",
    ignore_columns: Iterable[str] = DEFAULT_IGNORED_COLUMNS,
    ignore_row_order: bool = True,
) -> list[str]:
    """Compare two data frames value by value.

    Args:
        a: First frame (e.g. the local run).
        b: Second frame (e.g. the Slurm or resumed run).
        name: Table name used in the messages.
        ignore_columns: Column names left out of the comparison, in addition
            to every column whose name starts with ``wall_``.
        ignore_row_order: Sort both frames by all sortable columns first.

    Returns:
        Human-readable differences; empty when the frames are value-identical.

    """
    ignored = frozenset(ignore_columns)
    diffs: list[str] = []
    cols_a = [c for c in a.columns if not _is_ignored(str(c), ignored)]
    cols_b = [c for c in b.columns if not _is_ignored(str(c), ignored)]
    only_a = sorted(set(cols_a) - set(cols_b), key=str)
    only_b = sorted(set(cols_b) - set(cols_a), key=str)
    if only_a:
        diffs.append(f"{name}: columns only in the first run: {only_a}")
    if only_b:
        diffs.append(f"{name}: columns only in the second run: {only_b}")
    common = [c for c in cols_a if c in set(cols_b)]
    if len(a) != len(b):
        diffs.append(f"{name}: {len(a)} rows in the first run, {len(b)} in the second")
        return diffs
    for col in common:
        if a[col].dtype != b[col].dtype:
            diffs.append(f"{name}: column {col!r} has dtype {a[col].dtype} vs {b[col].dtype}")
    left = a[common]
    right = b[common]
    if ignore_row_order:
        left, right = _sorted(left), _sorted(right)
    else:
        left, right = left.reset_index(drop=True), right.reset_index(drop=True)
    for col in common:
        bad = np.flatnonzero(_column_mismatches(left[col], right[col]))
        if bad.size:
            examples = ", ".join(
                f"row {i}: {left[col].iloc[i]!r} != {right[col].iloc[i]!r}"
                for i in bad[:_MAX_EXAMPLES]
            )
            diffs.append(
                f"{name}: column {col!r} differs in {bad.size} of {len(left)} rows ({examples})"
            )
    return diffs


def tables_equal(
    dir_a: str | Path,
    dir_b: str | Path,
    tables: Iterable[str] = ("train", "eval"),
    ignore_columns: Iterable[str] = DEFAULT_IGNORED_COLUMNS,
) -> list[str]:
    """Compare the result tables of two runs value by value.

    Only cell values are compared: Parquet key-value metadata (provenance) and
    wall-clock columns are ignored, and so is row order.

    Args:
        dir_a: First run: working directory, ``results/`` or tables directory
            (see :func:`find_table`).
        dir_b: Second run, same convention.
        tables: Table names to compare, e.g. ``("train", "eval")``.
        ignore_columns: Column names to leave out (``wall_*`` always are).

    Returns:
        Human-readable differences; empty when every table is value-identical.

    """
    diffs: list[str] = []
    for table in tables:
        path_a, path_b = find_table(dir_a, table), find_table(dir_b, table)
        if path_a is None or path_b is None:
            for path, where in ((path_a, dir_a), (path_b, dir_b)):
                if path is None:
                    diffs.append(f"{table}: no {table}.parquet under {where}")
            continue
        frame_a = pq.read_table(path_a).to_pandas()
        frame_b = pq.read_table(path_b).to_pandas()
        diffs.extend(frames_equal(frame_a, frame_b, table, ignore_columns))
    return diffs


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m swarmscale.compare DIR_A DIR_B [TABLE ...]``.

    Args:
        argv: Arguments without the program name; ``sys.argv[1:]`` when None.

    Returns:
        0 when the tables are value-identical, 1 when they differ, 2 on misuse.

    """
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m swarmscale.compare",
        description="Compare result tables of two runs value by value.",
    )
    parser.add_argument("dir_a", type=Path)
    parser.add_argument("dir_b", type=Path)
    parser.add_argument("tables", nargs="*", default=["train", "eval"])
    args = parser.parse_args(argv)
    diffs = tables_equal(args.dir_a, args.dir_b, tuple(args.tables))
    for line in diffs:
        print(line)
    if not diffs:
        print(f"tables {', '.join(args.tables)}: value-identical")
    return 1 if diffs else 0


if __name__ == "__main__":
    raise SystemExit(main())
