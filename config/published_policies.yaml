# The authors' published policies through the whole DAG after training: their 10 seeds per
# task (experiment_GoTo-seed_{0..9}.pth, experiment_ObstacleAvoidance-seed_{0..9}.pth, from the
# authors' public code for the conference version) are imported (rule import_policy,
# swarmscale.policy.authors) instead of trained, then evaluated at the authors' protocol sizes
# N = 5..12 and the paper's zero-shot sizes 15..30, on the authors' test path: their test graph
# with their tie order, their start-grid arithmetic and their 8 test starts per task.
# Tables, figures, report and claims as for any study; the training-curve figure and claims
# (fig4, e1..e5) have no training table and say "not tested". Merged on top of
# config/config.yaml; every key not named here is the paper's. The network, task and training
# keys are those of config/authors_protocol.yaml (a test keeps the two equal), so each
# run config records the protocol the published policies were trained under.
#   snakemake --cores 2 --configfile config/published_policies.yaml --config imports="{dir: DIR}"
#   snakemake --cores 2 --configfile config/published_policies.yaml --config imports="{dir: DIR}" \
#       --report results/published_policies/report.html
# DIR holds the 20 files; a missing one is named when the DAG is parsed.

results: results/published_policies   # its own outputs, beside the paper study's

study:
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]   # the authors' 10 seeds
  variants: [dgql]         # DGQL as the authors trained it: their published weights

imports:
  variants: [dgql]         # dgql is read from DIR, not trained (no training jobs)
  dir: null                # the directory of the files: --config imports="{dir: DIR}"
  format: authors          # their state dict: conv1 = GATConv, lin1, lin2
  files: null              # their file names: experiment_GoTo-seed_{seed}.pth, experiment_ObstacleAvoidance-seed_{seed}.pth

env:
  grid_offsets: float64    # start-grid offsets in double precision, added to the float32 centre

tasks:                     # as config/authors_protocol.yaml (the protocol they were trained and tested under)
  go_to_position:
    reward: shared         # collective: every agent receives the swarm sum of -||p_j - g||
    eval_max_steps: 50     # 50-step test episodes
    index_feature: true    # the agent index 0..N-1 as a 7th input
  obstacle_avoidance:
    obstacle_radius: 0.05  # VMAS's default radius
    penalty_from: surface  # r_i = -||p_i - g|| - 2.5 max(0, 1 - s_i), s_i the surface distance
    d_thresh: 1.0          # the zone reaches 1.1 m from the centre and covers the goal
    train_spawn_std: 0.0   # one fixed training start; N(0, 0.1^2) centre noise at test time
    index_feature: true    # the agent index 0..N-1 as a 7th input

model:                     # their network: the layout of the files (checked on import)
  self_loops: false        # GAT without added self-loops
  dropout: 0.0             # no dropout
  activation: tanh         # tanh after the GAT layer
  head_layers: 1           # Linear(32, 32), ReLU, Linear(32, 9)
  n_obs: 7                 # the 6 observation values and the agent index
  train_graph: complete    # (how they were trained) fully connected over i != j, plus (0, 0)
  test_graph: authors      # k nearest incl. self (k = 5, stored), both directions, plus (0, 0)
  test_ties: topk          # ties between equal distances as their torch.topk breaks them

train:                     # how they were trained (recorded in each run config; nothing trains)
  n_agents: 5              # training swarm of 5 (stored): the zero-shot sizes are N > 5
  num_envs: 1              # one environment per seed
  exploration: joint       # one epsilon draw for the whole swarm
  eps_start: 0.99          # epsilon after episode e: max(0.05, 0.99 exp(-0.01 e))
  eps_min: 0.05            # its floor
  eps_decay: 0.01          # its decay
  eps_lag: 1               # applied after each episode
  grad_clip: 1.0           # gradient-norm clipping at 1
  target_update_unit: env_steps  # target copy every 200 environment steps (global counter)
  checkpoint: final        # the weights after episode 999

evaluate:
  n_agents: [5, 6, 7, 8, 9, 10, 11, 12, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30]  # theirs and the paper's
  episodes: 8              # their 8 test episodes per (model seed, N)
  starts: authors          # replayed: their 8 start centres per task (environment seed 6967), the same at every N

ablations:
  run: []                  # the published policies only

bench:                     # Fig. 1 is the paper study's; a small grid keeps the profile's own
  n_agents: [10, 100, 1000]
  hidden: [16, 32]
  k: [2, 5]
  layers: [1, 2]
  base_n_agents: 100
  decentralised_n: [10, 100]
  max_agents_timed: 16
  batch_agents: 256
  rounds: 2

report:
  kde_sizes: [5, 12, 20, 29]         # Fig. 6: two sizes of theirs, two of the paper's
  trajectory_sizes: [5, 12, 20, 29]  # Fig. 7 at the same sizes
