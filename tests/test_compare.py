from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from swarmscale.compare import find_table, frames_equal, main, tables_equal


def _write(root: Path, table: str, frame: pd.DataFrame, meta: dict[str, str] | None = None):
    path = root / "results" / "tables" / f"{table}.parquet"
    path.parent.mkdir(parents=True, exist_ok=True)
    arrow = pa.Table.from_pandas(frame, preserve_index=False)
    if meta is not None:
        arrow = arrow.replace_schema_metadata({**(arrow.schema.metadata or {}), **meta})
    pq.write_table(arrow, path)
    return path


def _train(**overrides) -> pd.DataFrame:
    frame = pd.DataFrame(
        {
            "task": ["go_to_position"] * 3,
            "variant": ["paper"] * 3,
            "seed": [0, 0, 1],
            "episode": [0, 1, 0],
            "return": [1.5, np.nan, -0.25],
            "wall_seconds": [0.1, 0.2, 0.3],
        }
    )
    for key, value in overrides.items():
        frame[key] = value
    return frame


@pytest.fixture
def runs(tmp_path: Path) -> tuple[Path, Path]:
    a, b = tmp_path / "a", tmp_path / "b"
    for root in (a, b):
        _write(root, "train", _train())
        _write(
            root,
            "eval",
            pd.DataFrame({"seed": [0, 1], "n_agents": [15, 30], "success": [1.0, 0.5]}),
        )
    return a, b


def test_identical_runs_have_no_differences(runs):
    a, b = runs
    assert tables_equal(a, b) == []


def test_wall_clock_and_provenance_metadata_are_ignored(runs, tmp_path):
    a, _ = runs
    c = tmp_path / "c"
    _write(
        c,
        "train",
        _train(wall_seconds=[9.0, 9.0, 9.0], wall_start=[1, 2, 3]),
        meta={"git_commit": "deadbeef", "created": "now"},
    )
    _write(c, "eval", pd.DataFrame({"seed": [0, 1], "n_agents": [15, 30], "success": [1.0, 0.5]}))
    assert tables_equal(a, c) == []


def test_value_difference_names_table_column_and_row(runs):
    a, b = runs
    _write(b, "train", _train(**{"return": [1.5, np.nan, -0.2500001]}))
    diffs = tables_equal(a, b, tables=("train",))
    assert len(diffs) == 1
    assert "train" in diffs[0] and "'return'" in diffs[0] and "1 of 3 rows" in diffs[0]


def test_nan_only_on_one_side_is_a_difference(runs):
    a, b = runs
    _write(b, "train", _train(**{"return": [1.5, 0.0, -0.25]}))
    assert any("'return'" in d for d in tables_equal(a, b, tables=("train",)))


def test_row_order_is_ignored(runs):
    a, b = runs
    _write(b, "train", _train().iloc[::-1])
    assert tables_equal(a, b, tables=("train",)) == []


def test_missing_table_and_missing_column_are_reported(runs, tmp_path):
    a, b = runs
    (b / "results" / "tables" / "eval.parquet").unlink()
    _write(b, "train", _train().drop(columns=["episode"]))
    diffs = tables_equal(a, b)
    assert any("columns only in the first run" in d and "episode" in d for d in diffs)
    assert any(d.startswith("eval: no eval.parquet") for d in diffs)


def test_row_count_and_dtype_differences(runs):
    a, b = runs
    _write(b, "train", _train().iloc[:2])
    assert any("3 rows in the first run, 2" in d for d in tables_equal(a, b, tables=("train",)))
    _write(b, "train", _train(seed=[0.0, 0.0, 1.0]))
    assert any("dtype" in d for d in tables_equal(a, b, tables=("train",)))


def test_list_cells_compare_element_wise():
    a = pd.DataFrame({"seed": [0, 1], "curve": [[1.0, np.nan], [2.0]]})
    b = pd.DataFrame({"seed": [0, 1], "curve": [[1.0, np.nan], [2.5]]})
    assert frames_equal(a, a.copy()) == []
    assert any("'curve'" in d for d in frames_equal(a, b))


def test_find_table_accepts_workdir_results_or_tables_dir(runs):
    a, _ = runs
    expected = a / "results" / "tables" / "train.parquet"
    assert find_table(a, "train") == expected
    assert find_table(a / "results", "train") == expected
    assert find_table(a / "results" / "tables", "train") == expected
    assert find_table(a, "nope") is None


def test_command_line_exit_codes(runs, capsys):
    a, b = runs
    assert main([str(a), str(b)]) == 0
    assert "value-identical" in capsys.readouterr().out
    _write(b, "eval", pd.DataFrame({"seed": [0, 1], "n_agents": [15, 30], "success": [1.0, 0.0]}))
    assert main([str(a), str(b), "eval"]) == 1
