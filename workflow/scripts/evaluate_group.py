"""Snakemake adapter of rules evaluate_main/evaluate_ablation: one (task, variant), all (seed, N).

params.jobs lists the (seed, N) pairs in the order of the episodes/positions/mcap output
lists; the policy inputs come in seed order (none for baselines).
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", str(snakemake.threads))

import logging

from swarmscale.config import validate_config
from swarmscale.evaluation.evaluate import evaluate_group

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
w, out = snakemake.wildcards, snakemake.output
jobs = [tuple(map(int, j)) for j in snakemake.params.jobs]
outputs = dict(zip(jobs, zip(out.episodes, out.positions, out.mcap, strict=True), strict=True))
seeds = list(dict.fromkeys(s for s, _ in jobs))  # the order of the policy inputs
policies = dict(zip(seeds, snakemake.input, strict=True)) if len(snakemake.input) else {
    s: None for s in seeds}
try:
    evaluate_group(validate_config(snakemake.config), w.task, w.variant, outputs, policies,
                   threads=snakemake.threads)
except Exception:
    logging.getLogger("evaluate").exception("evaluation failed")
    raise
