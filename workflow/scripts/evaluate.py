"""Snakemake adapter of rule evaluate: wildcards + config -> swarmscale.evaluate.evaluate_sizes."""

import os

os.environ.setdefault("OMP_NUM_THREADS", str(snakemake.threads))

import logging

from swarmscale.config import validate_config
from swarmscale.evaluate import evaluate_sizes

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
w = snakemake.wildcards
out = snakemake.output
outputs = {
    int(n): (out.episodes[i], out.positions[i], out.mcap[i])
    for i, n in enumerate(snakemake.params.sizes)
}
try:
    evaluate_sizes(
        validate_config(snakemake.config),
        task=w.task, variant=w.variant, seed=int(w.seed), outputs=outputs,
        policy_path=snakemake.input.policy if snakemake.input else None,
        threads=snakemake.threads,
    )
except Exception:
    logging.getLogger("evaluate").exception("evaluation failed")
    raise
