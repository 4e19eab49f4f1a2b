# Slurm profile for snakemake-executor-plugin-slurm 2.8 (Snakemake 9).
#
#   snakemake --workflow-profile workflow/profiles/slurm
#
# Every key is a Snakemake command-line option without its leading "--"
# (see `snakemake --help | grep slurm`). Values here are for the paper study;
# override per run on the command line, e.g. --jobs 8 or
# --set-resources train:runtime=30. docs/CLUSTER.md explains each choice.

executor: slurm
# At most this many Slurm jobs queued or running at once.
jobs: 50
# Finish every independent branch when one job fails; rerun the failed ones
# later with the same command.
keep-going: true
# After a crash or a kill, rerun jobs whose outputs Snakemake marked incomplete.
rerun-incomplete: true
printshellcmds: true
# Shared file systems lag: wait this long for an output to appear after a job
# ended before calling it missing.
latency-wait: 60
# Resubmit a job that failed (e.g. node failure, out of memory) once more.
retries: 1

# --- executor plugin settings (--slurm-*) ---------------------------------
# Query job states with squeue, not sacct: the test cluster (and many small
# clusters) runs without slurmdbd, and sacct then answers
# "Slurm accounting storage is disabled". This requires MinJobAge
# >= 3 x slurm-init-seconds-before-status-checks in slurm.conf, or the plugin
# falls back to sacct; scripts/slurm/cluster.sh sets MinJobAge=86400.
# On a cluster with slurmdbd, delete this line (sacct is the plugin default).
slurm-status-command: squeue
# First status poll this many seconds after a submission (plugin default 40).
slurm-init-seconds-before-status-checks: 10
# NOTE: the plugin (2.8.0) accepts slurm-no-account but does not read it; it
# always tries `sacct -u $USER -o Account` to guess an account and, when that
# fails (no accounting), submits without -A. Set the slurm_account resource
# only on clusters with accounting: it is validated with sacctmgr/sshare.
slurm-no-account: true
# Ask Slurm to requeue a job that its node lost (sbatch --requeue).
slurm-requeue: true
# Slurm's own stdout/stderr per job; the rules' log: files hold the job logs.
slurm-logdir: .snakemake/slurm_logs
# slurm-keep-successful-logs: true

# --- resources --------------------------------------------------------------
# runtime in minutes, mem_mb in MB. Threads (cpus_per_task) follow each rule's
# threads: unless set here. The repo's jobs use one torch thread per job.
default-resources:
  runtime: 30
  mem_mb: 1000
  # Follow each rule's threads: (the plugin would otherwise pass --cpus-per-task=threads
  # too; a number here would override every rule's threads).
  cpus_per_task: threads
  # slurm_partition: debug

# Per rule; names not in the DAG are ignored by Snakemake, so keep these in
# step with workflow/rules/*.smk (rules declare threads: only; resources live here
# and in workflow/profiles/default).
set-resources:
  train: &train_job
    # One (task, variant): every seed trained together in one process (8 seeds
    # of the paper: about 8 replays of 55 MB, one VMAS batch of 8 x 18 envs).
    runtime: 120
    mem_mb: 3000
    # GPU training (off by default; the paper's model is tiny and CPU-bound).
    # Use one of the two forms your cluster understands:
    # gres: "gpu:1"
    # gpu: 1
    # slurm_partition: gpu
  train_ablation: *train_job
  train_seed:
    # Scale-aware variants: one seed per job (N is drawn per seed).
    runtime: 60
    mem_mb: 1500
  import_policy:
    # Imported policies (imports.variants): one (task, variant), a small file per seed.
    runtime: 10
    mem_mb: 1000
  evaluate_main: &evaluate_job
    # One task: every main variant and baseline x seed x N (17 VMAS batches; the paper:
    # 8 + 8 + 1 blocks of 32 episodes each). evaluate_ablation: one variant, every seed x N.
    runtime: 60
    mem_mb: 2000
    # gres: "gpu:1"
  evaluate_ablation: *evaluate_job
  bench_cost:
    # Timing benchmark: ask for the whole node's attention and an exclusive
    # allocation so that neighbours do not disturb the measured cost.
    runtime: 60
    mem_mb: 4000
    slurm_extra: "'--exclusive'"
    # gres: "gpu:1"
  aggregate_train:
    runtime: 15
    mem_mb: 2000
  aggregate_eval:
    runtime: 15
    mem_mb: 4000
  aggregate_positions:
    runtime: 15
    mem_mb: 4000
  aggregate_bench:
    runtime: 10
    mem_mb: 1000
  ablation_group:
    runtime: 15
    mem_mb: 2000
  # The paper's claims rerun for every ablation variant (t-tests, no resampling).
  verdict_sensitivity:
    runtime: 15
    mem_mb: 2000
  # Per-size summary of the eval table.
  summary_table:
    runtime: 10
    mem_mb: 2000
  # Statistics of the paper's claims (bootstraps, mixed models).
  stats_claims: &report_job
    runtime: 30
    mem_mb: 2000
  # One job per figure; all sized alike.
  figure_fig1_cost: *report_job
  figure_fig4_training: *report_job
  figure_fig5_scaling: *report_job
  figure_fig6_kde: *report_job
  figure_fig7_trajectories: *report_job
  figure_fig_zero_shot: *report_job
  report_text: *report_job
  manifest: &small_job
    runtime: 10
    mem_mb: 1000
  resolved_config: *small_job
  archive:
    runtime: 30
    mem_mb: 2000
