"""Snakemake adapter of rule archive: MANIFEST.tsv -> deterministic swarmscale-artefacts.tar.gz."""

import logging

from swarmscale.analysis.publish import build_archive, zenodo_metadata
from swarmscale.config import config_hash

logging.basicConfig(filename=snakemake.log[0], filemode="w", level=logging.INFO)
digest = build_archive(snakemake.input[0], snakemake.output[0],
                       zenodo_metadata(config_hash(snakemake.config)))
logging.getLogger("archive").info("sha256 %s", digest)
