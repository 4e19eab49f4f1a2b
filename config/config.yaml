# swarmscale: the paper study (Aguzzi et al., AI 2025, 6(11):282).
# Defaults are the paper's Table 2; every choice the paper leaves open is in
# docs/DEVIATIONS.md. Every key is declared (type, bounds, meaning) by a dataclass
# field in src/swarmscale/config.py; the JSON Schema is written from them (make schema).

results: results           # directory every output of the DAG is written under

study:
  tasks: [go_to_position, obstacle_avoidance]  # the two VMAS tasks of Section 5.1
  seeds: [0, 1, 2, 3, 4, 5, 6, 7]               # training seeds (paper: 8 seeds, Fig. 5)
  variants: [dgql]                              # main variants: trained with every seed, evaluated at every N
  baselines: [random, greedy]                   # non-learned policies on the same evaluation episodes

env:                       # physics and episode settings shared by both tasks
  max_steps: 100           # steps per episode (paper: at most 100)
  agent_radius: 0.05       # agent disc radius in m (VMAS default; paper: unstated)
  dt: 0.1                  # simulation step in s (VMAS default)
  drag: 0.25               # linear drag (VMAS default)
  u_range: 1.0             # force per axis of a discrete action (VMAS default)
  contact_margin: 0.01     # distance in m within which bodies count as touching (our choice)
  grid_offsets: float32    # start-grid offsets computed in float32 | float64 (authors' code: double, then added)

tasks:
  go_to_position:
    goal: [-0.8, 0.8]          # goal g in m (paper Table 2 (0.8, 0.8), signs from the authors' code)
    spawn_center: [0.9, -0.9]  # mean start centre in m (authors' code: (1.5,-1.5) + (-0.6, 0.6))
    spawn_std: 0.4             # std of the start-centre noise in m (paper: N(0.6, 0.4^2))
    spacing: 0.15              # start-grid spacing in m (authors' code)
    reward: individual         # what an agent learns from: its own Eq. (16) reward (paper) | shared swarm sum (authors)
    penalty_from: centre       # obstacle distance of Eq. (17) from the centre (paper) | surface (authors); no obstacle here
    train_spawn_std: null      # start-centre noise in training and validation in m; null = spawn_std
    eval_max_steps: null       # evaluation episode length in steps; null = env.max_steps (authors: 50)
    obs_frame: world           # observation frame: world [x, y, vx, vy, gx, gy] | goal (centred on the goal)
    index_feature: false       # append the agent index as a feature (authors' code; model.n_obs: 7)
  obstacle_avoidance:
    goal: [-0.8, 0.8]          # goal g in m (paper Table 2)
    spawn_center: [0.6, -0.6]  # mean start centre in m (authors' code)
    spawn_std: 0.1             # std of the start-centre noise in m (authors' code, test time)
    spacing: 0.15              # start-grid spacing in m (authors' code)
    obstacle_center: [-0.1, 0.1]  # obstacle centre o in m (paper Table 2 (0.1, 0.1))
    obstacle_radius: 0.2       # obstacle radius R in m (paper Table 2)
    alpha: 2.5                 # obstacle penalty weight of Eq. (17) (paper: 2.5)
    d_thresh: 0.3              # penalty threshold of Eq. (17), centre distance in m (R + agent radius + 0.05)
    reward: individual         # what an agent learns from: its own Eq. (17) reward (paper and authors) | shared swarm sum
    penalty_from: centre       # obstacle distance of Eq. (17) from the centre (paper) | surface (authors, d_thresh 1.0)
    train_spawn_std: null      # start-centre noise in training and validation in m; null = spawn_std (authors: 0, fixed start)
    eval_max_steps: null       # evaluation episode length in steps; null = env.max_steps
    obs_frame: world           # observation frame: world [x, y, vx, vy, gx, gy] | goal (centred on the goal)
    index_feature: false       # append the agent index as a feature (authors' code; model.n_obs: 7)

model:                     # graph Q-network (Section 5.2)
  aggregator: gat          # message-passing layer: gat | gcn | sage | mean | max | sum | none (paper: GAT)
  hidden: 32               # embedding width d (paper: 32)
  layers: 1                # message-passing layers K (paper: 1)
  dropout: 0.1             # dropout after each message-passing layer (paper: 0.1)
  head_hidden: 32          # width of the MLP head's hidden layers (paper: 32)
  head_layers: 2           # hidden layers of the MLP head (paper: 2, ReLU)
  activation: relu         # non-linearity after message passing (paper: unstated)
  self_loops: true         # a node also sees its own embedding (paper: unstated)
  k: 5                     # neighbours per agent, k-NN recomputed every step (paper: 5)
  train_graph: knn         # graph of training and validation: knn (paper) | complete (authors: all others + (0, 0))
  test_graph: knn          # graph of evaluation: knn (paper, decentralised) | authors (k nearest incl. self, both directions)
  test_ties: index         # ties in the authors' test graph: index (stable sort, lower index) | topk (their torch.topk)
  n_obs: 6                 # observation [x, y, vx, vy, gx, gy] (paper); 7 with tasks.*.index_feature
  n_actions: 9             # discrete translations (paper: 9)

train:                     # DGQL, Algorithm 1
  episodes: 1000           # training episodes (paper: 1000)
  n_agents: 10             # training swarm size N_train (paper: 10)
  n_agents_range: null     # scale-aware training: [lo, hi] drawn per episode batch (paper: off)
  num_envs: 10             # episodes collected in parallel; totals unchanged (1 = paper's serial loop)
  lr: 0.001                # Adam learning rate (paper: 1e-3)
  buffer_capacity: 1000000 # replay capacity in swarm transitions (paper: 1e6)
  batch_size: 32           # transitions per gradient step (paper: 32)
  gamma: 0.99              # discount (paper: 0.99)
  target_update: 200       # hard target update every C steps (paper: 200)
  target_update_unit: grad_steps  # what C counts: grad_steps (paper, our reading) | env_steps (authors: global counter)
  eps_start: 1.0           # epsilon_0 (paper: 1)
  eps_min: 0.01            # epsilon_min (paper: 0.01)
  eps_decay: 0.001         # lambda in epsilon = max(eps_min, eps_start exp(-lambda episode)) (paper: 1e-3)
  eps_lag: 0               # episode e uses epsilon(e - eps_lag) (authors: 1, decayed after each episode)
  exploration: per_agent   # epsilon draw per agent (paper) or joint for the swarm
  grad_clip: null          # gradient-norm clip (paper: none)
  learning_starts: 32      # transitions before the first gradient step (one batch)
  updates_per_step: 1      # gradient steps per collected environment step (paper: 1)
  validate_every: 10       # greedy validation every this many episodes (paper: unstated)
  validation_episodes: 8   # validation episodes per round, fixed seeds (paper: unstated)
  validation_seed: 900000  # base seed of validation start states
  checkpoint: best         # policy.pt: best validation return (paper) | final weights (authors)
  backend: dense           # learning-step forward: dense k-NN form (tested equal to PyG, faster) or pyg (reference, eager only)
  compile: true            # compile the learning step and forwards with torch inductor, every aggregator (needs a C++ compiler; false = eager)

evaluate:                  # zero-shot evaluation (Section 5.2)
  n_agents: [10, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30]  # N_train and 15..30
  episodes: 32             # greedy episodes per (task, variant, seed, N), one VMAS batch
  seed: 1000000            # base seed: same start states for every policy at a (task, N, episode)
  goal_radius: 0.1         # 'arrived' radius around the goal in m
  distance_threshold: 0.2  # mean goal distance defining time_to_threshold, in m
  record_episodes: 4       # episodes per job copied to positions.parquet (figures)
  mcap_episodes: null      # episodes per job in trajectories.mcap (the first ones); null = every one
  batch_blocks: 128        # most (seed, episodes) blocks in one VMAS batch (~7 MB each at N=30): bounds memory
  hit_radius: 0.3          # obstacle_hits: centre distance in m counted as a hit (the authors' count)
  starts: suite            # start centres: suite (from seed + e) | authors (their 8 test starts per task, seed 6967)

imports:                   # main variants whose policies are read from files instead of trained
  variants: []             # imported variants (config/published_policies.yaml: [dgql], the authors' published policies)
  dir: null                # directory of the files; on the command line: --config imports="{dir: DIR}"
  format: authors          # file layout: authors (their state dict: conv1 = GATConv, lin1, lin2)
  files: null              # file name per task with {seed}; null = experiment_GoTo-seed_{seed}.pth, experiment_ObstacleAvoidance-seed_{seed}.pth

variants:                  # name -> flat overrides of model/train/task keys (README: Add an ablation)
  dgql: {}                 # the paper policy: Table 2 as above
  k1: {k: 1}               # neighbours per agent (Insight 5)
  k3: {k: 3}               # neighbours per agent
  k8: {k: 8}               # neighbours per agent
  layers2: {layers: 2}     # message-passing rounds K = 2 (Insight 5: receptive field)
  layers3: {layers: 3}     # message-passing rounds K = 3
  gcn: {aggregator: gcn}   # aggregator ablation (Section 7: GCN)
  sage: {aggregator: sage} # aggregator ablation (Section 7: GraphSAGE)
  mean: {aggregator: mean} # plain mean message passing
  max: {aggregator: max}   # plain max message passing
  sum: {aggregator: sum}   # plain sum message passing
  mlp: {aggregator: none}  # no message passing: each agent sees only its own observation
  scale_aware: {n_agents_range: [5, 15]}  # Section 6.1: training N drawn per episode batch
  # the authors' protocol (config/authors_protocol.yaml), one component at a time
  authors_reward:          # their rewards: collective Go-to-Position, surface-distance penalty zone
    tasks:                 # per task
      go_to_position: {reward: shared}                             # every agent learns the swarm sum
      obstacle_avoidance: {penalty_from: surface, d_thresh: 1.0}   # 2.5 max(0, 1 - surface distance)
  authors_learning:        # their learning loop: joint epsilon schedule, clipping, target, final weights
    exploration: joint     # one epsilon draw for the whole swarm
    eps_start: 0.99        # epsilon = max(0.05, 0.99 exp(-0.01 e)), applied after each episode
    eps_min: 0.05          # epsilon floor
    eps_decay: 0.01        # epsilon decay
    eps_lag: 1             # decayed after each episode: episodes 0 and 1 use 0.99
    grad_clip: 1.0         # gradient-norm clipping
    target_update_unit: env_steps  # target copy every 200 environment steps (global counter)
    checkpoint: final      # the weights after the last episode
  authors_network:         # their network and graphs
    self_loops: false      # GAT without added self-loops
    dropout: 0.0           # no dropout
    activation: tanh       # tanh after message passing
    head_layers: 1         # one hidden layer in the head
    index_feature: true    # the agent index as a 7th feature
    n_obs: 7               # (so 7 inputs)
    train_graph: complete  # fully connected training graph plus (0, 0)
    test_graph: authors    # k nearest incl. self, both directions, plus (0, 0)
  authors_world:           # their obstacle and training start (Obstacle Avoidance only)
    tasks:                 # radius 0.05 (VMAS's default), one fixed training start, noise at test time
      obstacle_avoidance: {obstacle_radius: 0.05, train_spawn_std: 0.0}  # (the obstacle task only)
  # the paper protocol's open choices made the other way (the sensitivity group)
  obstacle_r005:           # obstacle radius 0.05 instead of Table 2's 0.2
    tasks: {obstacle_avoidance: {obstacle_radius: 0.05}}  # (the obstacle task only)
  penalty_surface:         # the penalty zone measured from the surface, reaching 1 m (authors)
    tasks: {obstacle_avoidance: {penalty_from: surface, d_thresh: 1.0}}  # (the obstacle task only)
  head1: {head_layers: 1}  # one hidden layer in the head instead of two
  goal_frame: {obs_frame: goal}  # goal-centred observations (the paper's "local frame")
  no_self_loops: {self_loops: false}  # GAT without self-loops
  tanh: {activation: tanh} # tanh instead of ReLU after message passing

ablations:
  seeds: [0, 1, 2]         # training seeds of ablation variants (dgql reuses its main seeds)
  groups:                  # group name -> variants compared in that group's report section
    neighbours: [k1, k3, dgql, k8]                     # k
    layers: [dgql, layers2, layers3]                   # K
    aggregator: [dgql, gcn, sage, mean, max, sum]      # message-passing layer
    communication: [dgql, mlp]                         # does message passing earn its cost?
    scale: [dgql, scale_aware]                         # scale-aware training
    protocol: [dgql, authors_reward, authors_learning, authors_network, authors_world]  # the authors' protocol, by component
    sensitivity: [dgql, obstacle_r005, penalty_surface, head1, goal_frame, no_self_loops, tanh]  # the paper's open choices
  run: [neighbours, layers, aggregator, communication, scale, protocol, sensitivity]  # groups in the DAG

bench:                     # Fig. 1 cost microbenchmarks (Section 4.3); base d, k, K come from model:
  n_agents: [10, 100, 1000, 10000, 100000]   # swarm sizes N of the N sweep
  hidden: [8, 16, 32, 64, 128, 256]          # embedding widths d of the d sweep
  k: [1, 2, 4, 8, 16, 32]                    # neighbours k of the k sweep
  layers: [1, 2, 3]                          # message-passing layers K of the K sweep
  base_n_agents: 1000      # N of the d, k and K sweeps
  tie_head_width: true     # the MLP head width follows d in the d sweep
  decentralised_n: [10, 100, 1000, 10000]    # N at which the end-to-end decentralised step is timed
  max_agents_timed: 256    # agents the single-agent (ego) timing cycles over
  batch_agents: 4096       # agents per vectorised ego-step call (overhead-free check)
  min_run_time: 0.05       # seconds per case and round (torch.utils.benchmark)
  max_run_time: 10.0       # time budget in seconds for one slow case
  min_repeats: 3           # calls measured at least for slow cases
  rounds: 5                # interleaved measurement rounds over the whole grid
  warmup: 2                # warm-up calls per case
  devices: [cpu, cuda]     # devices measured; cuda only when torch sees one
  seed: 0                  # seed of the benchmark graphs and inputs

report:                    # statistics and figures
  seed: 20251101           # bootstrap seed: the report is bit-identical on rerun
  n_boot: 2000             # bootstrap resamples
  kde_sizes: [15, 20, 25, 29]        # swarm sizes of Fig. 6 (paper)
  trajectory_sizes: [15, 20, 26, 29] # swarm sizes of Fig. 7 (paper)
  claims: config/claims.yaml         # the paper's claims as statistical tests
