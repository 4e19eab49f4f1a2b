"""Snakemake adapter of the figure_* rules: tables -> results/figures/<name>.{pdf,png}."""

import logging

import pandas as pd

from swarmscale.analysis.figures import render
from swarmscale.config import validate_config

logging.basicConfig(filename=snakemake.log[0], filemode="w", level=logging.INFO)
tables = {name: pd.read_parquet(path) for name, path in snakemake.input.items()}
stem = snakemake.output.pdf.removesuffix(".pdf")
render(snakemake.params.figure, tables, stem, validate_config(snakemake.config))
