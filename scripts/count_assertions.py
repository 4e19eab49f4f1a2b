#!/usr/bin/env python3
"""Count the checks of the test suite, so that a refactoring can show none was lost.

Walks every ``*.py`` file under ``tests/`` (or the folders given) with :mod:`ast` and
counts, per file and in all:

- ``assert``: ``assert`` statements;
- ``raises``: ``pytest.raises`` / ``pytest.warns`` / ``pytest.fail`` uses;
- ``approx``: ``pytest.approx`` uses;
- ``assert_*``: calls of library checkers (``torch.testing.assert_close``,
  ``pd.testing.assert_frame_equal``, ``np.testing.assert_allclose``, ...), i.e. any call
  whose name starts with ``assert_``;
- ``tests``: ``test_*`` functions (before parametrisation).

A check in a helper counts once, however many tests call it: the count is of the
checks written, not of those executed. Usage::

    python scripts/count_assertions.py            # table per file and the total
    python scripts/count_assertions.py --total    # one line: the totals
    python scripts/count_assertions.py --json     # machine-readable, for diffs

Run it before and after a change to the tests (and after merging branches that add
tests): the total must not fall.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KINDS = ("assert", "raises", "approx", "assert_*", "tests")
RAISES = {"raises", "warns", "fail", "deprecated_call"}


def _call_name(node: ast.Call) -> str:
    func = node.func
    if isinstance(func, ast.Attribute):
        return func.attr
    if isinstance(func, ast.Name):
        return func.id
    return ""


def count_file(path: Path) -> Counter:
    """The counts of one Python file (see the module docstring for the kinds)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    counts: Counter = Counter({kind: 0 for kind in KINDS})
    for node in ast.walk(tree):
        if isinstance(node, ast.Assert):
            counts["assert"] += 1
        elif isinstance(node, ast.Call):
            name = _call_name(node)
            if name in RAISES:
                counts["raises"] += 1
            elif name == "approx":
                counts["approx"] += 1
            elif name.startswith("assert_"):
                counts["assert_*"] += 1
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name.startswith(
            "test_"
        ):
            counts["tests"] += 1
    return counts


def count(paths: list[Path]) -> dict[str, Counter]:
    """Counts per file (relative to the repository) for every ``*.py`` under ``paths``."""
    files = sorted({f for p in paths for f in ([p] if p.is_file() else p.rglob("*.py"))})
    def name(f: Path) -> str:
        f = f.resolve()
        return str(f.relative_to(ROOT)) if f.is_relative_to(ROOT) else str(f)

    return {name(f): count_file(f) for f in files}


def checks(c: Counter) -> int:
    """All checks of a count: every kind but the number of tests."""
    return sum(v for k, v in c.items() if k != "tests")


def main(argv: list[str] | None = None) -> int:
    """Print the counts (a table, ``--total`` or ``--json``); 0 on success."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="*", type=Path, default=[ROOT / "tests"])
    parser.add_argument("--json", action="store_true", help="per-file counts as JSON")
    parser.add_argument("--total", action="store_true", help="only the totals, one line")
    args = parser.parse_args(argv)
    missing = [str(p) for p in args.paths if not p.exists()]
    if missing:
        parser.error(f"no such file or folder: {', '.join(missing)}")
    per_file = count(args.paths)
    total: Counter = sum(per_file.values(), Counter({k: 0 for k in KINDS}))
    if args.json:
        json.dump({"files": {f: dict(c) for f, c in per_file.items()},
                   "total": dict(total), "checks": checks(total)}, sys.stdout, indent=1)
        print()
        return 0
    line = "  ".join(f"{k}={total[k]}" for k in KINDS)
    if args.total:
        print(f"checks={checks(total)}  {line}")
        return 0
    width = max(len(f) for f in per_file) if per_file else 10
    print(f"{'file':<{width}}  " + "  ".join(f"{k:>8}" for k in (*KINDS, "checks")))
    for f, c in per_file.items():
        print(f"{f:<{width}}  " + "  ".join(f"{c[k]:>8}" for k in KINDS) + f"  {checks(c):>8}")
    print(f"{'total':<{width}}  " + "  ".join(f"{total[k]:>8}" for k in KINDS)
          + f"  {checks(total):>8}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
