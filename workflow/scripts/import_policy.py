"""Snakemake adapter of rule import_policy: one (task, variant), the file of every seed.

params.seeds lists the seeds in the order of the input files and policy outputs; every file
is read and checked before any policy.pt is written (swarmscale.policy.authors).
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", str(snakemake.threads))

import logging

from swarmscale.config import validate_config
from swarmscale.policy.authors import import_policies

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
w, out = snakemake.wildcards, snakemake.output
try:
    study = validate_config(snakemake.config)
    seeds = [int(s) for s in snakemake.params.seeds]
    import_policies([(src, study.run(w.task, w.variant, s), dst)
                     for s, src, dst in zip(seeds, snakemake.input, out.policy, strict=True)])
except Exception:
    logging.getLogger("import_policy").exception("import failed")
    raise
