"""Snakemake adapter of rule verdict_sensitivity: tables + claims -> sensitivity.parquet + text."""

import logging

import pandas as pd

from swarmscale.analysis.sensitivity import sensitivity_rst, verdict_sensitivity
from swarmscale.tables import provenance, write_parquet, write_text

logging.basicConfig(filename=snakemake.log[0], filemode="w", level=logging.INFO)
tables = {name: pd.read_parquet(snakemake.input[name]) for name in ("train", "eval")}
table = verdict_sensitivity(snakemake.input.claims, tables, dict(snakemake.params.groups),
                            seed=snakemake.params.seed, n_boot=snakemake.params.n_boot)
write_parquet(table, snakemake.output.table, provenance(snakemake.config))
write_text(snakemake.output.rst, sensitivity_rst(table))
