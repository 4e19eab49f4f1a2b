"""Snakemake adapter of rule train: wildcards + config -> swarmscale.train.train."""

import os

os.environ.setdefault("OMP_NUM_THREADS", str(snakemake.threads))

import logging

from swarmscale.config import validate_config
from swarmscale.train import train

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
w = snakemake.wildcards
try:
    run = validate_config(snakemake.config).run(w.task, w.variant, int(w.seed))
    train(
        run,
        policy_path=snakemake.output.policy,
        curve_path=snakemake.output.curve,
        threads=snakemake.threads,
        progress=False,
    )
except Exception:
    logging.getLogger("train").exception("training failed")
    raise
