# The authors' protocol: the whole DAG (train, evaluate, tables, figures, report)
# with the settings of the authors' public code for the conference version of
# this study (shared/authors-protocol.md; "stored" where the stored results and
# the last commit differ). Merged on top of config/config.yaml, so every key
# not named here is the paper's. Each difference is one key; docs/DEVIATIONS.md
# lists them beside the paper's choice.
#   snakemake --cores 2 --configfile config/authors_protocol.yaml
#   snakemake --cores 2 --configfile config/authors_protocol.yaml --report results/authors_protocol/report.html

results: results/authors_protocol   # its own outputs, beside the paper study's

study:
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]   # 10 seeds
  variants: [dgql]         # DGQL, here under the authors' protocol

tasks:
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

model:
  self_loops: false        # GAT without added self-loops
  dropout: 0.0             # no dropout
  activation: tanh         # tanh after the GAT layer
  head_layers: 1           # Linear(32, 32), ReLU, Linear(32, 9)
  n_obs: 7                 # the 6 observation values and the agent index
  train_graph: complete    # fully connected over i != j, plus the (0, 0) edge
  test_graph: authors      # k nearest incl. self (k = 5, stored), both directions, plus (0, 0)

train:
  n_agents: 5              # training swarm of 5 (stored)
  num_envs: 1              # one environment per seed, as they trained
  exploration: joint       # one epsilon draw for the whole swarm
  eps_start: 0.99          # epsilon after episode e: max(0.05, 0.99 exp(-0.01 e))
  eps_min: 0.05            # its floor, reached from episode 300
  eps_decay: 0.01          # its decay
  eps_lag: 1               # applied after each episode: episodes 0 and 1 use 0.99
  grad_clip: 1.0           # gradient-norm clipping at 1
  target_update_unit: env_steps  # target copy every 200 environment steps (global counter)
  checkpoint: final        # the weights after episode 999, no best checkpoint

evaluate:
  n_agents: [5, 6, 7, 8, 9, 10, 11, 12]   # N = 5..12 (stored)
  episodes: 8              # 8 episodes per (model seed, N), the same starts at every N

ablations:
  run: []                  # the profile itself; its components are the `protocol` group of the paper run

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
  kde_sizes: [5, 8, 10, 12]          # Fig. 6 at sizes of this protocol
  trajectory_sizes: [5, 8, 10, 12]   # Fig. 7 at sizes of this protocol
