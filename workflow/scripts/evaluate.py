"""Snakemake adapter of rules evaluate_main/evaluate_ablation: one task, all (variant, seed, N).

params.jobs lists the (variant, seed, N) triples in the order of the episodes/positions/mcap
output lists; params.policies the (variant, seed) of each checkpoint input, in input order
(baselines have none).
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", str(snakemake.threads))

import logging

from swarmscale.config import validate_config
from swarmscale.evaluation.evaluate import evaluate_task

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
w, out = snakemake.wildcards, snakemake.output
jobs = [(str(v), int(s), int(n)) for v, s, n in snakemake.params.jobs]
outputs = dict(zip(jobs, zip(out.episodes, out.positions, out.mcap, strict=True), strict=True))
policies = {(v, s): None for v, s, _ in jobs}  # baselines: no checkpoint
policies.update(zip([(str(v), int(s)) for v, s in snakemake.params.policies], snakemake.input,
                    strict=True))
try:
    evaluate_task(validate_config(snakemake.config), w.task, outputs, policies,
                  threads=snakemake.threads)
except Exception:
    logging.getLogger("evaluate").exception("evaluation failed")
    raise
