"""Snakemake adapter of rule bench_cost: bench config -> swarmscale.bench.cost -> cost.parquet."""

import os

os.environ.setdefault("OMP_NUM_THREADS", str(snakemake.threads))

import logging

from swarmscale.bench.cost import cost as bench
from swarmscale.config import validate_config

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
study = validate_config(snakemake.config)
config = bench.BenchConfig.from_dict(snakemake.params.bench)
df = bench.run_cost_bench(config, study.model, threads=snakemake.threads)
summary = bench.summarise(df)
bench.write_cost_table(df, snakemake.output[0], snakemake.config, summary)
logging.getLogger("bench_cost").info("summary\n%s", bench.format_summary(summary))
