"""Snakemake adapter of rule stats_claims: tables + claims.yaml -> results/stats/claims.parquet."""

import logging

import pandas as pd

from swarmscale.analysis.claims import write_claims
from swarmscale.tables import provenance

logging.basicConfig(filename=snakemake.log[0], filemode="w", level=logging.INFO)
tables = {"train": pd.read_parquet(snakemake.input.train),
          "eval": pd.read_parquet(snakemake.input.eval)}
write_claims(
    snakemake.input.claims,
    tables,
    snakemake.output.claims,
    detail_parquet=snakemake.output.detail,
    metadata=provenance(snakemake.config),
    seed=snakemake.params.seed,
    n_boot=snakemake.params.n_boot,
    nested_seeds=snakemake.params.nested_seeds,
    nested_episodes=snakemake.params.nested_episodes,
)
