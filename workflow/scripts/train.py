"""Snakemake adapter of rules train/train_ablation/train_seed: one (task, variant), its seeds.

params.seeds lists the seeds in the order of the policy and curve output lists.
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", str(snakemake.threads))

import logging

from swarmscale.config import validate_config
from swarmscale.learn.train import train_seeds

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
w, out = snakemake.wildcards, snakemake.output


def as_list(paths):
    """Output paths as a list: train_seed's named outputs are single strings."""
    return [paths] if isinstance(paths, str) else list(paths)


try:
    study = validate_config(snakemake.config)
    runs = [study.run(w.task, w.variant, int(s)) for s in snakemake.params.seeds]
    train_seeds(runs, policy_paths=as_list(out.policy), curve_paths=as_list(out.curve),
                threads=snakemake.threads, progress=False)
except Exception:
    logging.getLogger("train").exception("training failed")
    raise
