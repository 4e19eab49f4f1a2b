"""Snakemake adapter of rule ablation_group: eval table -> per-group stats, summary, figure."""

import logging

import numpy as np
import pandas as pd

from swarmscale.analysis.ablation import compare_to_reference, degradation_beyond, summary_html
from swarmscale.analysis.figures.fig_ablation import fig_ablation
from swarmscale.tables import provenance, write_parquet, write_text

logging.basicConfig(filename=snakemake.log[0], filemode="w", level=logging.INFO)
group = snakemake.wildcards.group
variants = list(snakemake.params.variants)
ev_all = pd.read_parquet(snakemake.input.eval)
reference = snakemake.params.reference
ev = ev_all[ev_all["variant"].isin(set(variants) | {reference})]
rng = np.random.default_rng(snakemake.params.seed)
comp = compare_to_reference(ev, group, variants, rng, reference=reference,
                            n_boot=snakemake.params.n_boot)
deg = degradation_beyond(ev, group, variants, reference=reference,
                         n_train=snakemake.params.n_train)
meta = provenance(snakemake.config, group=group, variants=variants)
write_parquet(comp, snakemake.output.comparisons, meta)
write_parquet(deg, snakemake.output.degradation, meta)
write_text(snakemake.output.summary, summary_html(group, comp, deg))
fig_ablation(ev_all[ev_all["variant"].isin(set(variants) | {reference, "greedy"})],
             {group: variants}, snakemake.output.pdf.removesuffix(".pdf"),
             np.random.default_rng(snakemake.params.seed), n_boot=snakemake.params.n_boot,
             n_train=snakemake.params.n_train, base=reference,
             agent_radius=snakemake.config["env"]["agent_radius"])
