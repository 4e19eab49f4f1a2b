# Local profile: the settings of `make paper`.
#
#   snakemake --workflow-profile workflow/profiles/default
#
# Pass it explicitly: Snakemake 9 looks for profiles/default/ next to the Snakefile
# (the repository root here), not for workflow/profiles/default/. Keys are
# command-line options without "--"; the command line wins.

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

# Resources live in the profiles only (rules declare threads:). runtime in minutes,
# mem_mb in MB; the Slurm profile sizes the same rules for a cluster. Locally they
# only matter with --resources mem_mb=... (a cap on what runs at once). Rules not
# named here get Snakemake's default resources.
set-resources:
  train: &train_job
    # One (task, variant): every seed trained together in one process.
    runtime: 120
    mem_mb: 3000
  train_ablation: *train_job
  train_seed:
    # Scale-aware variants: one seed per job.
    runtime: 60
    mem_mb: 1500
  import_policy:
    # Imported policies: one (task, variant), a small file per seed.
    runtime: 10
    mem_mb: 1000
  evaluate_main: &evaluate_job
    # One task: every main variant and baseline x seed x N (one VMAS batch per N).
    runtime: 60
    mem_mb: 2000
  evaluate_ablation: *evaluate_job  # one ablation variant of a task: every seed x N
  aggregate_train: &aggregate_job
    runtime: 15
    mem_mb: 2000
  aggregate_eval: *aggregate_job
  aggregate_positions:
    runtime: 15
    mem_mb: 4000
  ablation_group:
    runtime: 15
    mem_mb: 2000
