"""Snakemake adapter of rule report_text: claims + tables -> claims table, captions, provenance."""

import logging
from pathlib import Path

import pandas as pd

from swarmscale.analysis.report import write_captions, write_claims_table, write_provenance

logging.basicConfig(filename=snakemake.log[0], filemode="w", level=logging.INFO)
names = ("train", "eval", "positions", "bench")
paths = {name: snakemake.input[name] for name in names}
tables = {name: pd.read_parquet(path) for name, path in paths.items()}
claims = pd.read_parquet(snakemake.input.claims)
detail = pd.read_parquet(snakemake.input.claims_detail)
write_claims_table(claims, snakemake.output.claims_rst, "rst", detail)
write_claims_table(claims, snakemake.output.claims_md, "md", detail)
write_claims_table(claims, snakemake.output.claims_html, "html", detail)
write_captions(tables, claims, Path(snakemake.output.captions[0]).parent,
               snakemake.input.claims_yaml, snakemake.params.variant, snakemake.params.figures)
write_provenance(snakemake.config, snakemake.output.provenance, paths)
