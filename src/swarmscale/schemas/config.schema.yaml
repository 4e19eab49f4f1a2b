# JSON Schema (draft 2020-12) of config/config.yaml, validated by workflow/rules/common.smk
# (snakemake.utils.validate) and by the CLI. GENERATED from the dataclasses in
# src/swarmscale/config.py by `make schema`; do not edit (a test compares the two).
$schema: https://json-schema.org/draft/2020-12/schema
title: swarmscale study configuration
description: Every key is documented in config/config.yaml and src/swarmscale/config.py. additionalProperties
  is false everywhere, so a misspelled key fails validation naming it.
type: object
additionalProperties: false
required:
- results
- study
- env
- tasks
- model
- train
- evaluate
- variants
- ablations
- bench
- report
properties:
  results:
    type: string
    minLength: 1
    description: Directory every output of the DAG is written under (a profile can move it).
  study:
    type: object
    additionalProperties: false
    description: Which tasks, seeds, variants and baselines the study runs (the ``study:`` section).
    properties:
      tasks:
        type: array
        items:
          enum:
          - go_to_position
          - obstacle_avoidance
        uniqueItems: true
        minItems: 1
        description: Tasks in the study (the two VMAS tasks of Section 5.1).
      seeds:
        type: array
        items:
          type: integer
          minimum: 0
        uniqueItems: true
        minItems: 1
        description: Training seeds of the main variants.
      variants:
        type: array
        items:
          type: string
          pattern: ^[A-Za-z0-9_]+$
        uniqueItems: true
        minItems: 1
        description: 'Main variants: trained with every seed, evaluated at every N (the paper: dgql).'
      baselines:
        type: array
        items:
          enum:
          - random
          - greedy
        uniqueItems: true
        description: Non-learned policies evaluated on the same episodes.
    required:
    - tasks
    - seeds
    - variants
    - baselines
  env:
    type: object
    additionalProperties: false
    description: Physics and episode settings shared by both tasks.
    properties:
      max_steps:
        type: integer
        minimum: 1
        description: 'Episode length in steps (paper: at most 100).'
      agent_radius:
        type: number
        exclusiveMinimum: 0
        description: Agent disc radius in metres (VMAS default).
      dt:
        type: number
        exclusiveMinimum: 0
        description: Simulation step in seconds (VMAS default).
      drag:
        type: number
        minimum: 0
        maximum: 1
        description: Linear drag of the VMAS world (VMAS default).
      u_range:
        type: number
        exclusiveMinimum: 0
        description: Force magnitude per axis of a discrete action (VMAS default).
      contact_margin:
        type: number
        minimum: 0
        description: Extra distance (metres) within which two bodies count as in contact.
      grid_offsets:
        enum:
        - float32
        - float64
        description: 'Precision of the start-grid offsets (column or row - (count - 1) / 2) * spacing
          before they are added to the float32 centre: float32 (computed in float32) or float64 (computed
          in double precision, then added: the authors'' code); they differ by up to 6e-8 m.'
    required:
    - max_steps
    - agent_radius
    - dt
    - drag
    - u_range
    - contact_margin
  tasks:
    type: object
    additionalProperties: false
    description: Task name -> its geometry and reward (TaskConfig).
    properties:
      go_to_position:
        type: object
        additionalProperties: false
        description: The go_to_position task (keys of TaskConfig).
        properties:
          goal:
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
            description: 'Goal position g in metres (paper Table 2: (0.8, 0.8) with signs dropped).'
          spawn_center:
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
            description: Mean of the swarm's start centre in metres.
          spawn_std:
            type: number
            minimum: 0
            description: Std of the Gaussian noise added to the start centre, per episode (metres).
          spacing:
            type: number
            exclusiveMinimum: 0
            description: Spacing of the square start grid around the centre (metres).
          obstacle_center:
            anyOf:
            - type: array
              items:
                type: number
              minItems: 2
              maxItems: 2
            - type: 'null'
            description: Obstacle centre o in metres; ``None`` for a task without obstacle.
          obstacle_radius:
            type: number
            exclusiveMinimum: 0
            description: 'Obstacle radius R in metres (paper Table 2: 0.2).'
          alpha:
            type: number
            minimum: 0
            description: 'Weight of the obstacle penalty in Eq. (17) (paper: 2.5).'
          d_thresh:
            type: number
            minimum: 0
            description: Penalty threshold distance d_thresh of Eq. (17), centre to centre (metres).
          reward:
            enum:
            - individual
            - shared
            description: 'What each agent learns from: individual (its own Eq. 16/17 reward, the paper)
              or shared (the swarm''s sum, every agent the same value: the authors'' Go-to-Position reward).'
          penalty_from:
            enum:
            - centre
            - surface
            description: 'Where Eq. (17)''s obstacle distance is measured from: centre (||p_i - o||, the
              paper) or surface (||p_i - o|| - R - agent_radius, the authors'' code, with d_thresh 1.0).'
          train_spawn_std:
            anyOf:
            - type: number
              minimum: 0
            - type: 'null'
            description: Start-centre noise of training and validation episodes (metres); None = spawn_std.
              The authors' Obstacle Avoidance trained from one fixed start (0) and tested with noise.
          eval_max_steps:
            anyOf:
            - type: integer
              minimum: 1
            - type: 'null'
            description: Length of evaluation episodes in steps; None = max_steps (the authors tested
              Go-to-Position for 50 steps).
          obs_frame:
            enum:
            - world
            - goal
            description: 'Frame of an agent''s position and goal in its observation: world ([x, y, vx,
              vy, gx, gy], the authors'' code) or goal ([x - gx, y - gy, vx, vy, 0, 0]: centred on the
              goal, one reading of the paper''s "normalized to a local frame").'
          index_feature:
            type: boolean
            description: Append the agent's index 0..N-1 as a 7th observation feature, unnormalised (the
              authors' code; it breaks permutation invariance). The model's n_obs must then be 7.
        required:
        - goal
        - spawn_center
        - spawn_std
        - spacing
      obstacle_avoidance:
        type: object
        additionalProperties: false
        description: The obstacle_avoidance task (keys of TaskConfig).
        properties:
          goal:
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
            description: 'Goal position g in metres (paper Table 2: (0.8, 0.8) with signs dropped).'
          spawn_center:
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
            description: Mean of the swarm's start centre in metres.
          spawn_std:
            type: number
            minimum: 0
            description: Std of the Gaussian noise added to the start centre, per episode (metres).
          spacing:
            type: number
            exclusiveMinimum: 0
            description: Spacing of the square start grid around the centre (metres).
          obstacle_center:
            anyOf:
            - type: array
              items:
                type: number
              minItems: 2
              maxItems: 2
            - type: 'null'
            description: Obstacle centre o in metres; ``None`` for a task without obstacle.
          obstacle_radius:
            type: number
            exclusiveMinimum: 0
            description: 'Obstacle radius R in metres (paper Table 2: 0.2).'
          alpha:
            type: number
            minimum: 0
            description: 'Weight of the obstacle penalty in Eq. (17) (paper: 2.5).'
          d_thresh:
            type: number
            minimum: 0
            description: Penalty threshold distance d_thresh of Eq. (17), centre to centre (metres).
          reward:
            enum:
            - individual
            - shared
            description: 'What each agent learns from: individual (its own Eq. 16/17 reward, the paper)
              or shared (the swarm''s sum, every agent the same value: the authors'' Go-to-Position reward).'
          penalty_from:
            enum:
            - centre
            - surface
            description: 'Where Eq. (17)''s obstacle distance is measured from: centre (||p_i - o||, the
              paper) or surface (||p_i - o|| - R - agent_radius, the authors'' code, with d_thresh 1.0).'
          train_spawn_std:
            anyOf:
            - type: number
              minimum: 0
            - type: 'null'
            description: Start-centre noise of training and validation episodes (metres); None = spawn_std.
              The authors' Obstacle Avoidance trained from one fixed start (0) and tested with noise.
          eval_max_steps:
            anyOf:
            - type: integer
              minimum: 1
            - type: 'null'
            description: Length of evaluation episodes in steps; None = max_steps (the authors tested
              Go-to-Position for 50 steps).
          obs_frame:
            enum:
            - world
            - goal
            description: 'Frame of an agent''s position and goal in its observation: world ([x, y, vx,
              vy, gx, gy], the authors'' code) or goal ([x - gx, y - gy, vx, vy, 0, 0]: centred on the
              goal, one reading of the paper''s "normalized to a local frame").'
          index_feature:
            type: boolean
            description: Append the agent's index 0..N-1 as a 7th observation feature, unnormalised (the
              authors' code; it breaks permutation invariance). The model's n_obs must then be 7.
        required:
        - goal
        - spawn_center
        - spawn_std
        - spacing
        - obstacle_center
        - obstacle_radius
        - alpha
        - d_thresh
  model:
    type: object
    additionalProperties: false
    description: Graph Q-network architecture and the k-NN neighbourhood it reads.
    properties:
      aggregator:
        enum:
        - gat
        - gcn
        - sage
        - mean
        - max
        - sum
        - none
        description: 'Message-passing layer: gat, gcn, sage, mean, max, sum, or none (no communication).'
      hidden:
        type: integer
        minimum: 1
        description: 'Width d of the message-passing embeddings (paper: 32).'
      layers:
        type: integer
        minimum: 1
        description: 'Number K of message-passing layers / communication rounds (paper: 1).'
      dropout:
        type: number
        minimum: 0
        exclusiveMaximum: 1
        description: 'Dropout on the embedding after each message-passing layer (paper: 0.1).'
      head_hidden:
        type: integer
        minimum: 1
        description: 'Width of each hidden layer of the MLP head (paper: 32).'
      head_layers:
        type: integer
        minimum: 0
        description: 'Number of hidden layers of the MLP head (paper: 2, ReLU).'
      activation:
        enum:
        - relu
        - tanh
        - elu
        description: 'Non-linearity after each message-passing layer (relu, tanh or elu; paper: unstated).'
      self_loops:
        type: boolean
        description: 'Whether a node also attends to / aggregates its own embedding (paper: unstated).'
      k:
        type: integer
        minimum: 1
        description: 'Neighbours per agent in the k-NN graph, recomputed every step (paper: 5).'
      train_graph:
        enum:
        - knn
        - complete
        description: 'Graph of training and validation: knn (the paper) or complete (the authors'' code:
          every other agent, plus one (0, 0) edge, independent of positions).'
      test_graph:
        enum:
        - knn
        - authors
        description: 'Graph of evaluation: knn (the paper, decentralised execution of Algorithm 2) or
          authors (k nearest including self, every edge in both directions, plus (0, 0); duplicates count).'
      test_ties:
        enum:
        - index
        - topk
        description: 'How the authors'' test graph picks among agents at equal distance: index (a stable
          sort, the lower index first) or topk (torch.topk(largest=False) over ||p_j - p_i|| as the authors''
          code computes them, neighbours and edges in their order); test_graph: authors.'
      n_obs:
        enum:
        - 6
        - 7
        description: Observation width [x, y, vx, vy, gx, gy] (fixed by the tasks); 7 with the agent-index
          feature (index_feature).
      n_actions:
        const: 9
        description: Number of discrete actions (fixed by the tasks).
    required:
    - aggregator
    - hidden
    - layers
    - dropout
    - head_hidden
    - head_layers
    - activation
    - self_loops
    - k
    - train_graph
    - test_graph
    - n_obs
    - n_actions
  train:
    type: object
    additionalProperties: false
    description: DGQL training hyperparameters (Algorithm 1, paper Table 2).
    properties:
      episodes:
        type: integer
        minimum: 1
        description: 'Training episodes T_max (paper: 1000).'
      n_agents:
        type: integer
        minimum: 2
        description: 'Training swarm size N_train (paper: 10).'
      n_agents_range:
        anyOf:
        - type: array
          items:
            type: integer
            minimum: 2
          minItems: 2
          maxItems: 2
        - type: 'null'
        description: 'Scale-aware training: draw N per episode batch uniformly from [lo, hi] (None = fixed).'
      num_envs:
        type: integer
        minimum: 1
        description: Episodes collected in parallel in one VMAS batch; totals are unchanged (1 = paper).
      lr:
        type: number
        exclusiveMinimum: 0
        description: 'Adam learning rate (paper: 1e-3).'
      buffer_capacity:
        type: integer
        minimum: 1
        description: 'Replay capacity in whole-swarm transitions (paper: 1e6).'
      batch_size:
        type: integer
        minimum: 1
        description: 'Transitions per gradient step (paper: 32).'
      gamma:
        type: number
        minimum: 0
        maximum: 1
        description: 'Discount factor (paper: 0.99).'
      target_update:
        type: integer
        minimum: 1
        description: 'Hard target-network update period, in target_update_unit (paper: 200).'
      target_update_unit:
        enum:
        - grad_steps
        - env_steps
        description: 'What target_update counts: grad_steps (gradient steps, our reading of the paper)
          or env_steps (environment steps of the whole run, one global counter: the authors'' code).'
      eps_start:
        type: number
        minimum: 0
        maximum: 1
        description: 'epsilon_0 of epsilon = max(eps_min, eps_start * exp(-eps_decay * episode)) (paper:
          1).'
      eps_min:
        type: number
        minimum: 0
        maximum: 1
        description: 'epsilon_min (paper: 0.01).'
      eps_decay:
        type: number
        minimum: 0
        description: 'Decay rate lambda per episode (paper: 1e-3).'
      eps_lag:
        type: integer
        minimum: 0
        description: 'Episodes the schedule lags: episode e uses epsilon(e - eps_lag), eps_start before
          (the authors'' code decays after each episode, so its episodes 0 and 1 both use eps_start: 1).'
      exploration:
        enum:
        - per_agent
        - joint
        description: 'epsilon-greedy draw: per_agent (paper) or joint (one draw for the whole swarm).'
      grad_clip:
        anyOf:
        - type: number
          exclusiveMinimum: 0
        - type: 'null'
        description: Gradient-norm clipping threshold (None = off, as in the paper).
      learning_starts:
        type: integer
        minimum: 1
        description: Transitions in the buffer before the first gradient step (= one batch).
      updates_per_step:
        type: integer
        minimum: 1
        description: 'Gradient steps per collected environment step (paper: 1).'
      validate_every:
        type: integer
        minimum: 1
        description: Run greedy validation every this many episodes (and after the last).
      validation_episodes:
        type: integer
        minimum: 1
        description: Greedy validation episodes per validation round (fixed seeds).
      validation_seed:
        type: integer
        minimum: 0
        description: Base seed of the validation episodes' start states.
      checkpoint:
        enum:
        - best
        - final
        description: 'Weights saved as policy.pt: best (the best validation return, the paper) or final
          (the weights after the last episode, the authors'' code).'
      backend:
        enum:
        - pyg
        - dense
        description: 'Forward of the learning step: dense (k-NN gather form, tested equal to PyG) or pyg
          (the PyG layers, the reference; eager only, seed by seed).'
      compile:
        type: boolean
        description: 'Compile the learning step of every aggregator (gradient step, target and acting
          forwards) with torch inductor: same maths, float rounding differs from eager; needs a C++ compiler.
          With false, the same step runs eagerly.'
    required:
    - episodes
    - n_agents
    - n_agents_range
    - num_envs
    - lr
    - buffer_capacity
    - batch_size
    - gamma
    - target_update
    - target_update_unit
    - eps_start
    - eps_min
    - eps_decay
    - eps_lag
    - exploration
    - grad_clip
    - learning_starts
    - updates_per_step
    - validate_every
    - validation_episodes
    - validation_seed
    - checkpoint
    - backend
    - compile
  evaluate:
    type: object
    additionalProperties: false
    description: Zero-shot evaluation protocol.
    properties:
      n_agents:
        type: array
        items:
          type: integer
          minimum: 2
        uniqueItems: true
        minItems: 1
        description: Swarm sizes to evaluate (the training size and 15..30).
      episodes:
        type: integer
        minimum: 1
        description: Greedy episodes per (task, variant, seed, N), one VMAS batch.
      seed:
        type: integer
        minimum: 0
        description: 'Base seed: episode e at size N of a task starts from the same state for every policy.'
      goal_radius:
        type: number
        exclusiveMinimum: 0
        description: Radius around the goal that counts as 'arrived' (frac_in_goal), metres.
      distance_threshold:
        type: number
        exclusiveMinimum: 0
        description: Mean goal distance that defines time_to_threshold, metres.
      record_episodes:
        type: integer
        minimum: 0
        description: Episodes per job whose positions go to positions.parquet (the MCAP holds all).
      mcap_episodes:
        anyOf:
        - type: integer
          minimum: 1
        - type: 'null'
        description: Episodes per job written to trajectories.mcap (the first ones); null = every episode.
      batch_blocks:
        type: integer
        minimum: 1
        description: 'Most blocks (one seed''s episodes; a deterministic baseline''s one for all seeds)
          in one VMAS batch of an evaluation job; more are played in near-equal batches of at most this
          many. Bounds the memory of a batch (about 7 MB per block at N = 30 and 32 episodes, so 128 blocks
          is about 1 GB: docs/PERFORMANCE.md); the values do not depend on it.'
      hit_radius:
        type: number
        exclusiveMinimum: 0
        description: 'Centre distance to the obstacle (metres) within which an agent-step counts as a
          hit in obstacle_hits: the authors'' count (surface distance <= 0.2 with their 0.05 m obstacle).'
      starts:
        enum:
        - suite
        - authors
        description: 'Start centres of the evaluation episodes: suite (episode e from the seed seed +
          e) or authors (the authors'' 8 test centres per task, their environment seed 6967, replayed
          from swarmscale/data/authors_test_starts.csv; episodes <= 8). Both are the same at every N.'
    required:
    - n_agents
    - episodes
    - seed
    - goal_radius
    - distance_threshold
    - record_episodes
    - batch_blocks
    - hit_radius
  variants:
    type: object
    minProperties: 1
    description: Variant name -> flat overrides of model, train and task keys.
    propertyNames:
      pattern: ^[A-Za-z0-9_]+$
    additionalProperties:
      type:
      - object
      - 'null'
      additionalProperties: false
      properties:
        aggregator:
          $ref: '#/properties/model/properties/aggregator'
        hidden:
          $ref: '#/properties/model/properties/hidden'
        layers:
          $ref: '#/properties/model/properties/layers'
        dropout:
          $ref: '#/properties/model/properties/dropout'
        head_hidden:
          $ref: '#/properties/model/properties/head_hidden'
        head_layers:
          $ref: '#/properties/model/properties/head_layers'
        activation:
          $ref: '#/properties/model/properties/activation'
        self_loops:
          $ref: '#/properties/model/properties/self_loops'
        k:
          $ref: '#/properties/model/properties/k'
        train_graph:
          $ref: '#/properties/model/properties/train_graph'
        test_graph:
          $ref: '#/properties/model/properties/test_graph'
        test_ties:
          $ref: '#/properties/model/properties/test_ties'
        n_obs:
          $ref: '#/properties/model/properties/n_obs'
        n_actions:
          $ref: '#/properties/model/properties/n_actions'
        episodes:
          $ref: '#/properties/train/properties/episodes'
        n_agents:
          $ref: '#/properties/train/properties/n_agents'
        n_agents_range:
          $ref: '#/properties/train/properties/n_agents_range'
        num_envs:
          $ref: '#/properties/train/properties/num_envs'
        lr:
          $ref: '#/properties/train/properties/lr'
        buffer_capacity:
          $ref: '#/properties/train/properties/buffer_capacity'
        batch_size:
          $ref: '#/properties/train/properties/batch_size'
        gamma:
          $ref: '#/properties/train/properties/gamma'
        target_update:
          $ref: '#/properties/train/properties/target_update'
        target_update_unit:
          $ref: '#/properties/train/properties/target_update_unit'
        eps_start:
          $ref: '#/properties/train/properties/eps_start'
        eps_min:
          $ref: '#/properties/train/properties/eps_min'
        eps_decay:
          $ref: '#/properties/train/properties/eps_decay'
        eps_lag:
          $ref: '#/properties/train/properties/eps_lag'
        exploration:
          $ref: '#/properties/train/properties/exploration'
        grad_clip:
          $ref: '#/properties/train/properties/grad_clip'
        learning_starts:
          $ref: '#/properties/train/properties/learning_starts'
        updates_per_step:
          $ref: '#/properties/train/properties/updates_per_step'
        validate_every:
          $ref: '#/properties/train/properties/validate_every'
        validation_episodes:
          $ref: '#/properties/train/properties/validation_episodes'
        validation_seed:
          $ref: '#/properties/train/properties/validation_seed'
        checkpoint:
          $ref: '#/properties/train/properties/checkpoint'
        backend:
          $ref: '#/properties/train/properties/backend'
        compile:
          $ref: '#/properties/train/properties/compile'
        max_steps:
          $ref: '#/properties/env/properties/max_steps'
        agent_radius:
          $ref: '#/properties/env/properties/agent_radius'
        dt:
          $ref: '#/properties/env/properties/dt'
        drag:
          $ref: '#/properties/env/properties/drag'
        u_range:
          $ref: '#/properties/env/properties/u_range'
        contact_margin:
          $ref: '#/properties/env/properties/contact_margin'
        grid_offsets:
          $ref: '#/properties/env/properties/grid_offsets'
        goal:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/goal'
        spawn_center:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/spawn_center'
        spawn_std:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/spawn_std'
        spacing:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/spacing'
        obstacle_center:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/obstacle_center'
        obstacle_radius:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/obstacle_radius'
        alpha:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/alpha'
        d_thresh:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/d_thresh'
        reward:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/reward'
        penalty_from:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/penalty_from'
        train_spawn_std:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/train_spawn_std'
        eval_max_steps:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/eval_max_steps'
        obs_frame:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/obs_frame'
        index_feature:
          $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/index_feature'
        tasks:
          type: object
          additionalProperties: false
          description: Per-task overrides of task keys (they win over the flat ones).
          properties:
            go_to_position:
              type: object
              additionalProperties: false
              properties:
                goal:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/goal'
                spawn_center:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/spawn_center'
                spawn_std:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/spawn_std'
                spacing:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/spacing'
                obstacle_center:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/obstacle_center'
                obstacle_radius:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/obstacle_radius'
                alpha:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/alpha'
                d_thresh:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/d_thresh'
                reward:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/reward'
                penalty_from:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/penalty_from'
                train_spawn_std:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/train_spawn_std'
                eval_max_steps:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/eval_max_steps'
                obs_frame:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/obs_frame'
                index_feature:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/index_feature'
            obstacle_avoidance:
              type: object
              additionalProperties: false
              properties:
                goal:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/goal'
                spawn_center:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/spawn_center'
                spawn_std:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/spawn_std'
                spacing:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/spacing'
                obstacle_center:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/obstacle_center'
                obstacle_radius:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/obstacle_radius'
                alpha:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/alpha'
                d_thresh:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/d_thresh'
                reward:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/reward'
                penalty_from:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/penalty_from'
                train_spawn_std:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/train_spawn_std'
                eval_max_steps:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/eval_max_steps'
                obs_frame:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/obs_frame'
                index_feature:
                  $ref: '#/properties/tasks/properties/obstacle_avoidance/properties/index_feature'
  ablations:
    type: object
    additionalProperties: false
    description: Ablation variants' seeds and the groups compared (the ``ablations:`` section).
    properties:
      seeds:
        type: array
        items:
          type: integer
          minimum: 0
        uniqueItems: true
        minItems: 1
        description: Training seeds of ablation variants (main variants reuse their study seeds).
      groups:
        type: object
        additionalProperties:
          type: array
          items:
            type: string
            pattern: ^[A-Za-z0-9_]+$
          uniqueItems: true
          minItems: 1
        description: Group name -> variants compared in that group's report section.
      run:
        type: array
        items:
          type: string
        uniqueItems: true
        description: Groups in the DAG (a subset of groups).
    required:
    - seeds
    - groups
    - run
  bench:
    type: object
    additionalProperties: false
    description: The cost-benchmark grid and timing protocol (the ``bench:`` config section, Fig. 1).
    properties:
      n_agents:
        type: array
        items:
          type: integer
          minimum: 2
        uniqueItems: true
        minItems: 1
        description: Swarm sizes N of the n sweep.
      hidden:
        type: array
        items:
          type: integer
          minimum: 1
        uniqueItems: true
        minItems: 1
        description: Widths d of the d sweep.
      k:
        type: array
        items:
          type: integer
          minimum: 1
        uniqueItems: true
        minItems: 1
        description: Neighbour counts k of the k sweep.
      layers:
        type: array
        items:
          type: integer
          minimum: 1
        uniqueItems: true
        minItems: 1
        description: Layer counts K of the K sweep.
      base_n_agents:
        type: integer
        minimum: 2
        description: 'Swarm size of the d, k and K sweeps (d, k, K of the base point: the study''s model).'
      tie_head_width:
        type: boolean
        description: 'The MLP head''s hidden width follows d (paper: both 32).'
      decentralised_n:
        type: array
        items:
          type: integer
          minimum: 2
        uniqueItems: true
        minItems: 1
        description: Swarm sizes at which the end-to-end ``act`` (with its O(N^2) sensing) is also timed.
      max_agents_timed:
        type: integer
        minimum: 1
        description: Agents the single-agent ``ego`` measurement cycles over (sampled without replacement).
      batch_agents:
        type: integer
        minimum: 1
        description: Agents of one ``ego_batch`` call (sampled with replacement, so the same for every
          N).
      min_run_time:
        type: number
        exclusiveMinimum: 0
        description: Seconds of measurement per case, round and clock (``blocked_autorange``).
      max_run_time:
        type: number
        exclusiveMinimum: 0
        description: Seconds of measurement at most per case for calls slower than ``min_run_time``.
      min_repeats:
        type: integer
        minimum: 1
        description: Calls per case, over all rounds, for calls slower than ``min_run_time`` (budget allowing).
      rounds:
        type: integer
        minimum: 1
        description: Interleaved measurement rounds over the whole grid (times are pooled).
      warmup:
        type: integer
        minimum: 0
        description: Untimed calls per case before the first round.
      devices:
        type: array
        items:
          enum:
          - cpu
          - cuda
        uniqueItems: true
        minItems: 1
        description: Devices to time; cuda is skipped when unavailable.
      seed:
        type: integer
        minimum: 0
        description: Seed of the weights, positions, observations and agent samples.
  report:
    type: object
    additionalProperties: false
    description: Statistics and figures of the report (the ``report:`` config section).
    properties:
      seed:
        type: integer
        minimum: 0
        description: 'Bootstrap seed: the report is bit-identical on rerun.'
      n_boot:
        type: integer
        minimum: 1
        description: Bootstrap resamples.
      kde_sizes:
        type: array
        items:
          type: integer
          minimum: 2
        uniqueItems: true
        minItems: 1
        description: 'Swarm sizes of Fig. 6 (paper: 15, 20, 25, 29); sizes of evaluate.n_agents.'
      trajectory_sizes:
        type: array
        items:
          type: integer
          minimum: 2
        uniqueItems: true
        minItems: 1
        description: 'Swarm sizes of Fig. 7 (paper: 15, 20, 26, 29); sizes of evaluate.n_agents.'
      claims:
        type: string
        minLength: 1
        description: Path of the paper's claims as statistical tests (relative to the working directory).
      nested_seeds:
        anyOf:
        - type: array
          items:
            type: integer
            minimum: 0
          uniqueItems: true
          minItems: 1
        - type: 'null'
        description: 'Seeds of a study nested in this one (the paper''s 8): the claims table adds its
          verdicts.'
      nested_episodes:
        anyOf:
        - type: integer
          minimum: 1
        - type: 'null'
        description: Evaluation episodes of that nested study (its first ones); null = all of this study's.
    required:
    - seed
    - n_boot
    - kde_sizes
    - trajectory_sizes
    - claims
  imports:
    type: object
    additionalProperties: false
    description: Main variants whose policies are read from files, not trained (the ``imports:`` section).
    properties:
      variants:
        type: array
        items:
          type: string
          pattern: ^[A-Za-z0-9_]+$
        uniqueItems: true
        description: Main variants (of study.variants) whose policy of each task and seed is imported
          from a file in dir (rule import_policy) instead of trained; they have no training curve.
      dir:
        anyOf:
        - type: string
          minLength: 1
        - type: 'null'
        description: 'Directory of the files (absolute, or relative to the working directory); the DAG
          needs it when variants is not empty: --config imports="{dir: DIR}" names it on the command line.'
      format:
        const: authors
        description: 'Layout of the files: authors (the state dict of the authors'' public code, conv1
          = GATConv, lin1, lin2; swarmscale.policy.authors maps it onto the study''s model).'
      files:
        anyOf:
        - type: object
          additionalProperties:
            type: string
        - type: 'null'
        description: File name per task, {seed} standing for the training seed; null = the authors' names
          (experiment_GoTo-seed_{seed}.pth, experiment_ObstacleAvoidance-seed_{seed}.pth).
    required:
    - variants
    - dir
    - format
    - files
