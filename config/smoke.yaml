# The same DAG as config/config.yaml in minutes (tests and CI). Merged on top of
# config/config.yaml: `snakemake --cores 2 --configfile config/smoke.yaml`.

study:
  seeds: [0, 1]            # two training seeds (enough for seed-level statistics to run)

env:
  max_steps: 25            # short episodes

train:
  episodes: 16             # a few episodes
  num_envs: 4              # four in parallel
  target_update: 20        # so the target network is updated within the run
  validate_every: 8        # validate twice
  validation_episodes: 4   # four per round: as many as num_envs, so validation runs the
                           # acting forward's compiled graph instead of compiling its own

evaluate:
  n_agents: [10, 15, 20, 25]  # N_train and three zero-shot sizes (a trend needs three)
  episodes: 4              # four episodes per job
  record_episodes: 2       # two episodes per job into positions.parquet

ablations:
  seeds: [0]               # one seed per ablation variant
  groups:                  # one two-variant ablation, end to end
    smoke_k: [dgql, k3]    # k = 5 (paper) vs k = 3
  run: [smoke_k]           # only that group runs

bench:                     # a tiny cost grid (seconds)
  n_agents: [10, 20, 40]
  hidden: [8, 16]
  k: [1, 2]
  layers: [1, 2]
  base_n_agents: 20
  decentralised_n: [10, 20, 40]
  max_agents_timed: 8
  batch_agents: 64
  min_run_time: 0.005
  min_repeats: 2
  rounds: 2
  warmup: 1

report:
  n_boot: 200              # fewer bootstrap resamples
  kde_sizes: [15, 20]      # sizes present in evaluate.n_agents
  trajectory_sizes: [15, 20]  # sizes present in evaluate.n_agents
