"""Snakemake adapter of rule aggregate_bench: cost tables -> results/tables/bench.parquet."""

import logging

from swarmscale.aggregate import aggregate_bench

logging.basicConfig(filename=snakemake.log[0], filemode="w", level=logging.INFO)
aggregate_bench(snakemake.input, snakemake.output[0])
logging.getLogger("aggregate_bench").info("wrote %s", snakemake.output[0])
