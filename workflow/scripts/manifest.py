"""Snakemake adapter of rule manifest: every report artefact -> results/MANIFEST.tsv."""

import logging

from swarmscale.analysis.publish import write_manifest
from swarmscale.config import config_hash

logging.basicConfig(filename=snakemake.log[0], filemode="w", level=logging.INFO)
write_manifest(list(snakemake.input), dict(snakemake.params.rules), config_hash(snakemake.config),
               snakemake.output[0])
