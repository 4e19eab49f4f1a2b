"""Snakemake adapter of rules aggregate_{eval,train,positions}: job tables -> one table."""

import logging

from swarmscale.aggregate import aggregate

logging.basicConfig(
    filename=snakemake.log[0], filemode="w", level=logging.INFO,
    format="%(asctime)s %(name)s %(levelname)s %(message)s",
)
try:
    aggregate(list(snakemake.input), snakemake.output[0], snakemake.params.table)
except Exception:
    logging.getLogger("aggregate").exception("aggregation failed")
    raise
