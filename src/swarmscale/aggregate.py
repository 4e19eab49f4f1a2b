"""Concatenate per-job Parquet files into one study table.

The inputs are an explicit list (the Snakemake rule's ``input:``), never a
directory walk. :func:`aggregate` writes the eval, train and positions
tables: every input must have exactly the columns of the table's schema
(:mod:`swarmscale.tables`); rows are cast safely to the schema's types and
concatenated in input order. The output carries provenance: the input files
with their sha256 and the config hash each recorded, plus the usual versions
and commit (:func:`swarmscale.tables.provenance`). :func:`aggregate_bench`
writes the bench table, whose columns are the cost glossary
:data:`swarmscale.bench.cost.COLUMNS`.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Iterable, Sequence
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from swarmscale.tables import SCHEMAS, SchemaError, provenance, sha256_file, to_table, write_table

log = logging.getLogger(__name__)


def aggregate(
    paths: Sequence[str | Path],
    out_path: str | Path,
    schema: pa.Schema | str,
    variants: Sequence[str] | None = None,
) -> pa.Table:
    """Concatenate per-job tables into ``out_path``, schema-checked, with provenance.

    Args:
        paths: The per-job Parquet files, in the order their rows should appear.
        out_path: Destination table.
        schema: A schema or a table name of :data:`swarmscale.tables.SCHEMAS`
            (``eval``, ``train``, ``positions``).
        variants: If given, keep only rows whose ``variant`` is in this list.

    Returns:
        The written table.

    Raises:
        SchemaError: Naming the first input whose columns or types do not fit.
        FileNotFoundError: Naming a missing input.
    """
    if isinstance(schema, str):
        if schema not in SCHEMAS:
            raise ValueError(f"schema: unknown table {schema!r}; expected one of {list(SCHEMAS)}")
        schema = SCHEMAS[schema]
    tables = []
    inputs = []
    for p in map(Path, paths):
        if not p.is_file():
            raise FileNotFoundError(f"{p}: input table not found")
        try:
            table = pq.read_table(p)
        except (pa.ArrowInvalid, OSError) as err:
            raise SchemaError(f"{p}: not a readable Parquet file: {err}") from None
        table = to_table(table, schema, where=str(p))
        if variants is not None:
            mask = pc.is_in(table["variant"], value_set=pa.array(list(variants)))
            table = table.filter(mask)
        meta = {k.decode(): v.decode() for k, v in (pq.read_schema(p).metadata or {}).items()}
        inputs.append({
            "path": str(p), "sha256": sha256_file(p), "rows": table.num_rows,
            "config_hash": meta.get("swarmscale.config_hash"),
        })
        tables.append(table)
    out = pa.concat_tables(tables) if tables else schema.empty_table()
    meta = provenance(None, inputs=json.dumps(inputs), n_inputs=len(inputs))
    write_table(out, out_path, schema, meta)
    log.info("aggregated %d files, %d rows -> %s", len(inputs), out.num_rows, out_path)
    return out


def aggregate_bench(inputs: Iterable[str | Path], output: str | Path) -> Path:
    """Concatenate cost tables into ``results/tables/bench.parquet`` (columns normalised).

    Rows are sorted by (path, method, device, sweep, n_agents, hidden, k, layers);
    the provenance of the first input is kept.

    Raises:
        ValueError: Naming the columns of :data:`swarmscale.bench.cost.COLUMNS` the
            inputs lack.
    """
    from swarmscale.bench.cost import COLUMNS
    from swarmscale.tables import read_metadata, write_parquet

    inputs = [Path(p) for p in inputs]
    frames = [pd.read_parquet(p) for p in inputs]
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(COLUMNS))
    missing = sorted(set(COLUMNS) - set(df.columns))
    if missing:
        raise ValueError(f"aggregate_bench: inputs lack column(s) {missing}")
    df = df[list(COLUMNS)].sort_values(
        ["path", "method", "device", "sweep", "n_agents", "hidden", "k", "layers"],
        kind="stable", ignore_index=True,
    )
    meta = read_metadata(inputs[0]) if inputs else {}
    meta["swarmscale.inputs"] = ",".join(str(p) for p in inputs)
    return write_parquet(df, output, meta)
