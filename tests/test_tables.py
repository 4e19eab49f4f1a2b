"""docs/METRICS.md and swarmscale.tables describe the same columns, both ways; atomic writes."""

import re
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from swarmscale.evaluation.metrics import METRIC_COLUMNS
from swarmscale.tables import (
    EVAL_SCHEMA,
    POSITIONS_SCHEMA,
    SCHEMAS,
    TRAIN_SCHEMA,
    SchemaError,
    atomic_path,
    describe,
    to_table,
    write_table,
    write_text,
)

DOC = Path(__file__).resolve().parents[1] / "docs" / "METRICS.md"


def doc_tables() -> dict[str, list[dict[str, str]]]:
    tables: dict[str, list[dict[str, str]]] = {}
    current = None
    for line in DOC.read_text().splitlines():
        head = re.match(r"^## (\w+)\s*$", line)
        if head:
            current = head.group(1)
            tables[current] = []
            continue
        if line.startswith("#"):  # any other heading ends the table
            current = None
            continue
        if current and line.startswith("| ") and not line.startswith(("| name", "| ---")):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            assert len(cells) == 4, f"bad glossary row: {line}"
            name, type_, unit, definition = cells
            tables[current].append(
                {"name": name.strip("`"), "type": type_, "unit": unit, "definition": definition}
            )
    return tables


def test_doc_has_every_table_and_no_other():
    assert set(doc_tables()) == set(SCHEMAS)


@pytest.mark.parametrize("table", list(SCHEMAS))
def test_doc_matches_code_both_ways(table):
    doc = doc_tables()[table]
    code = describe(SCHEMAS[table])
    doc_names = [r["name"] for r in doc]
    code_names = [r["name"] for r in code]
    assert sorted(set(doc_names) - set(code_names)) == [], "documented but not in the schema"
    assert sorted(set(code_names) - set(doc_names)) == [], "in the schema but not documented"
    assert doc_names == code_names, "same columns, same order"
    for d, c in zip(doc, code, strict=True):
        assert d == c, f"{table}.{c['name']}: doc {d} != code {c}"


def test_every_field_has_description_and_unit():
    for schema in SCHEMAS.values():
        for f in schema:
            assert f.metadata[b"description"] and f.metadata[b"unit"], f.name


def test_required_identity_columns():
    ident = ["task", "variant", "seed", "k", "layers", "aggregator", "n_train"]
    assert EVAL_SCHEMA.names[:12] == ident + ["n_agents", "episode", "episode_seed", "start_x",
                                              "start_y"]
    assert TRAIN_SCHEMA.names == ident + [
        "episode", "collective_return", "td_loss", "epsilon", "env_steps", "grad_steps",
        "wall_seconds", "val_return",
    ]
    assert POSITIONS_SCHEMA.names == [
        "task", "variant", "seed", "n_agents", "episode", "step", "agent", "x", "y"
    ]
    assert POSITIONS_SCHEMA.field("x").type == pa.float32()
    assert tuple(EVAL_SCHEMA.names[12:]) == METRIC_COLUMNS


def test_to_table_rejects_missing_and_extra_columns():
    df = pd.DataFrame({"task": ["a"], "oops": [1]})
    with pytest.raises(SchemaError, match=r"missing columns .*unexpected columns \['oops'\]"):
        to_table(df, POSITIONS_SCHEMA, "x.parquet")


def test_write_table_keeps_schema_and_metadata(tmp_path):
    df = pd.DataFrame({
        "task": ["t"], "variant": ["v"], "seed": [1], "n_agents": [2], "episode": [0],
        "step": [0], "agent": [1], "x": [0.5], "y": [0.25],
    })
    path = write_table(df, tmp_path / "p.parquet", POSITIONS_SCHEMA, {"swarmscale.a": "b"})
    schema = pq.read_schema(path)
    assert schema.field("step").type == pa.int32()
    assert schema.field("x").type == pa.float32()
    assert schema.field("task").type == pa.string()
    assert schema.field("x").metadata[b"unit"] == b"m"
    assert schema.metadata[b"swarmscale.a"] == b"b"
    assert not list(tmp_path.glob(".*tmp*"))


def test_bench_columns_documented_both_ways():
    from swarmscale.bench.cost import COLUMNS

    text = DOC.read_text().split("# Cost benchmark", 1)[1]
    names = re.findall(r"^\| `(\w+)` \|", text, flags=re.M)
    assert names == list(COLUMNS)


def test_atomic_path_renames_on_success_and_cleans_up_on_failure(tmp_path):
    dest = tmp_path / "sub" / "out.txt"
    with atomic_path(dest) as tmp:
        assert tmp.parent == dest.parent and tmp.name.startswith(".out.txt.tmp")
        tmp.write_text("one")
        assert not dest.exists()  # nothing under the final name until the block succeeds
    assert dest.read_text() == "one"
    with pytest.raises(RuntimeError), atomic_path(dest) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed")
    assert dest.read_text() == "one"  # the finished file is untouched
    assert sorted(p.name for p in dest.parent.iterdir()) == ["out.txt"]
    assert write_text(dest, "two") == dest and dest.read_text() == "two"


def test_package_versions_are_the_installed_ones_and_a_fresh_copy():
    from importlib import metadata

    from swarmscale.tables import package_versions

    got = package_versions(("pandas", "no-such-package-swarmscale"))
    assert got == {"pandas": metadata.version("pandas"),
                   "no-such-package-swarmscale": "not installed"}
    got["pandas"] = "edited"  # the per-process cache hands out copies
    assert package_versions(("pandas",)) == {"pandas": metadata.version("pandas")}
