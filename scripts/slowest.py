#!/usr/bin/env python3
"""The slowest tests of a pytest log, each with its share of the session's wall time.

Reads the ``--durations`` block and the closing line (``... in 913.20s``) of a pytest
output (``make test`` prints the slowest 25) and prints the ``N`` slowest entries with
their seconds and their share of the session's wall time. Under pytest-xdist tests run
side by side, so the shares can add up to more than 100 %.

Usage::

    python scripts/slowest.py pytest.log        # the ten slowest
    python scripts/slowest.py pytest.log 25
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

DURATION = re.compile(
    r"^(?P<seconds>\d+(?:\.\d+)?)s (?P<phase>setup|call|teardown)\s+(?P<test>\S.*)$")
CLOSING = re.compile(r" in (?P<seconds>\d+(?:\.\d+)?)s(?: \(|\s*=*\s*$)")


def parse(text: str) -> tuple[list[tuple[float, str, str]], float]:
    """``([(seconds, phase, test), ...] slowest first, session seconds)`` of a pytest log."""
    rows = [(float(m["seconds"]), m["phase"], m["test"].strip())
            for line in text.splitlines() if (m := DURATION.match(line.strip()))]
    totals = [float(m["seconds"]) for line in text.splitlines()
              if ("passed" in line or "failed" in line) and (m := CLOSING.search(line))]
    if not rows:
        raise SystemExit("no --durations block in the log (run pytest with --durations=N)")
    if not totals:
        raise SystemExit("no closing line ('N passed ... in X s') in the log")
    return sorted(rows, reverse=True), totals[-1]


def main(argv: list[str]) -> int:
    """Print the table; 0 on success."""
    if not argv or len(argv) > 2:
        raise SystemExit(__doc__)
    rows, total = parse(Path(argv[0]).read_text(errors="replace"))
    top = rows[: int(argv[1]) if len(argv) == 2 else 10]
    print(f"session wall time {total:.0f} s; the {len(top)} slowest:")
    for seconds, phase, test in top:
        print(f"{seconds:8.1f} s  {100 * seconds / total:5.1f} %  {phase:<8} {test}")
    listed = sum(s for s, _, _ in top)
    print(f"{listed:8.1f} s  {100 * listed / total:5.1f} %  together")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
