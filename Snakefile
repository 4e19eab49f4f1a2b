# swarmscale: regenerate, check and extend "Scaling Swarm Coordination with GNNs"
# (Aguzzi et al., AI 2025). This file is the table of contents; logic lives in
# src/swarmscale, rules in workflow/rules, one file per stage.

from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


report: "report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/train.smk"
include: "workflow/rules/import.smk"
include: "workflow/rules/evaluate.smk"
include: "workflow/rules/summary.smk"
include: "workflow/rules/bench.smk"
include: "workflow/rules/ablate.smk"
include: "workflow/rules/report.smk"


rule all:
    input:
        report_targets(),
        ablation_targets(),
