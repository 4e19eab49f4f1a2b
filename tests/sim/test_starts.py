"""The authors' test starts: the committed table is the shared one, parsed exactly."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from swarmscale.starts import (
    AUTHORS_STARTS_FILE,
    authors_test_episodes,
    authors_test_starts,
    read_starts,
)

SHARED = Path(__file__).resolve().parents[3] / "shared" / "authors-test-starts.csv"
SHARED_ABS = Path("/work/shared/authors-test-starts.csv")


def _data_lines(text):
    return [line for line in text.splitlines() if line.strip() and not line.startswith("#")]


def test_the_committed_copy_equals_the_shared_file():
    source = next((p for p in (SHARED, SHARED_ABS) if p.is_file()), None)
    if source is None:
        pytest.skip("shared/authors-test-starts.csv is not on this machine")
    committed = (resources.files("swarmscale") / AUTHORS_STARTS_FILE).read_text()
    assert _data_lines(committed) == _data_lines(source.read_text())
    assert "6967" in committed.split("task,episode")[0]  # the provenance header is there


def test_eight_paired_starts_per_task_as_float32():
    starts = authors_test_starts()
    assert set(starts) == {"go_to_position", "obstacle_avoidance"}
    assert authors_test_episodes() == 8 and all(len(v) == 8 for v in starts.values())
    assert starts["go_to_position"][0] == (1.09122467, -1.16718519)
    # 9 significant digits: the decimal text round-trips the float32 value exactly
    for centres in starts.values():
        for x, y in centres:
            for v in (x, y):
                assert float(f"{np.float32(v):.9g}") == v


@pytest.mark.parametrize("text,needle", [
    ("task,ep,x,y\n", "expected the header"),
    ("task,episode,x,y\ngo_to_position,0,a,1\n", "bad row"),
    ("task,episode,x,y\ngo_to_position,1,0,0\n", "expected 0..E-1"),
])
def test_a_bad_table_is_named(text, needle):
    with pytest.raises(ValueError, match=needle):
        read_starts(text.splitlines())
