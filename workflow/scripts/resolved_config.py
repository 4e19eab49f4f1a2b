"""Snakemake adapter of rule resolved_config: the merged, validated config as JSON."""

import json
from pathlib import Path

from swarmscale.config import config_hash, validate_config

study = validate_config(snakemake.config)
runs = {f"{t}/{v}/{s}": study.run(t, v, s).to_dict() for t, v, s in study.policy_jobs()}
doc = {"config": snakemake.config, "config_hash": config_hash(snakemake.config), "runs": runs}
Path(snakemake.output[0]).write_text(json.dumps(doc, indent=1, sort_keys=True, default=list))
