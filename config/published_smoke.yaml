# The published-policies profile in seconds (tests): merged on top of config/config.yaml and
# config/published_policies.yaml. One task, two seeds, three sizes (N = 12 has ties on the
# start grid), two of the authors' starts, a tiny cost grid.
#   snakemake --cores 2 --configfile config/published_policies.yaml config/published_smoke.yaml \
#       --config imports="{dir: DIR}"
# (targets, if any, go before --config: it takes every word after it as a key=value pair)

study:
  tasks: [obstacle_avoidance]  # one task (the import and the test path are the same for both)
  seeds: [0, 1]            # two seeds (the files experiment_ObstacleAvoidance-seed_{0,1}.pth)
  baselines: [greedy]      # the claims' crowding control (random's claim a1 is then not tested)

evaluate:
  n_agents: [5, 12, 15]    # one size of theirs at N = k, one with grid ties, one zero-shot
  episodes: 2              # the authors' starts 0 and 1
  record_episodes: 1       # one episode per job into positions.parquet

bench:                     # a tiny cost grid (seconds)
  n_agents: [10, 20]
  hidden: [8]
  k: [1, 2]
  layers: [1]
  base_n_agents: 20
  decentralised_n: [10, 20]
  max_agents_timed: 8
  batch_agents: 64
  min_run_time: 0.005
  min_repeats: 2
  rounds: 1
  warmup: 1

report:
  n_boot: 200              # fewer bootstrap resamples
  kde_sizes: [5, 12]       # sizes present in evaluate.n_agents
  trajectory_sizes: [5, 12]
