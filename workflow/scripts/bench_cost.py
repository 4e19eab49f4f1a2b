"""Snakemake adapter of rule bench_cost: bench config -> swarmscale.bench.cost -> cost.parquet."""

import os

os.environ.setdefault("OMP_NUM_THREADS", str(snakemake.threads))

import logging

from swarmscale.bench.cost import run_cost_bench, write_cost_table
from swarmscale.bench.cost_fit import format_summary, summarise
from swarmscale.config import validate_config

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
study = validate_config(snakemake.config)
df = run_cost_bench(study.bench, study.model, threads=snakemake.threads)
summary = summarise(df)
write_cost_table(df, snakemake.output[0], snakemake.config, summary)
logging.getLogger("bench_cost").info("summary\n%s", format_summary(summary))
