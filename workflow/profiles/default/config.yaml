# Local profile: the default for `snakemake` run in the repository root.
#
#   snakemake --workflow-profile workflow/profiles/default   (or just: snakemake)
#
# Snakemake 9 picks up workflow/profiles/default/ automatically as the workflow
# profile. Keys are command-line options without "--"; the command line wins.

# Two cores: the size of the machine the study is timed on (DESIGN.md).
cores: 2
# Finish every independent branch when one job fails.
keep-going: true
# After a crash or a kill, rerun jobs whose outputs are marked incomplete
# instead of stopping with "IncompleteFilesException".
rerun-incomplete: true
printshellcmds: true
# Seconds to wait for an output file after its job ended (slow file systems).
latency-wait: 10
# Per-job logs are declared by each rule's log: directive (results/logs/...).
show-failed-logs: true
