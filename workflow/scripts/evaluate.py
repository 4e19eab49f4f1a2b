"""Snakemake adapter of rule evaluate: wildcards + config -> swarmscale.evaluate."""

import os

os.environ.setdefault("OMP_NUM_THREADS", str(snakemake.threads))

import logging

from swarmscale.config import validate_config
from swarmscale.evaluate import evaluate

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
w = snakemake.wildcards
try:
    evaluate(
        validate_config(snakemake.config),
        task=w.task, variant=w.variant, seed=int(w.seed), n_agents=int(w.n),
        policy_path=snakemake.input[0] if len(snakemake.input) else None,
        episodes_path=snakemake.output.episodes,
        positions_path=snakemake.output.positions,
        mcap_path=snakemake.output.mcap,
        threads=snakemake.threads,
    )
except Exception:
    logging.getLogger("evaluate").exception("evaluation failed")
    raise
