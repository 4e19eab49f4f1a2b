"""Snakemake adapter of rule summary_table: eval table -> protocol.parquet + its report text."""

import logging

import pandas as pd

from swarmscale.analysis.summary import summary_rst, summary_table
from swarmscale.tables import provenance, write_parquet, write_text

logging.basicConfig(filename=snakemake.log[0], filemode="w", level=logging.INFO)
table = summary_table(pd.read_parquet(snakemake.input.eval))
write_parquet(table, snakemake.output.table, provenance(snakemake.config))
write_text(snakemake.output.rst, summary_rst(table, list(snakemake.params.variants)))
