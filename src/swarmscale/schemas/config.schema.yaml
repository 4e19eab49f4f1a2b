# JSON Schema (draft 2020-12) of config/config.yaml; see the comments there for each key.
# Validated by workflow/rules/common.smk (snakemake.utils.validate) and by the CLI.
$schema: https://json-schema.org/draft/2020-12/schema
title: swarmscale study configuration
description: Every key is documented in config/config.yaml. additionalProperties is false everywhere,
  so a misspelled key fails validation naming it.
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
    description: directory every output of the DAG is written under
  study:
    type: object
    additionalProperties: false
    properties:
      tasks:
        type: array
        items:
          enum:
          - go_to_position
          - obstacle_avoidance
        minItems: 1
        uniqueItems: true
      seeds: &id003
        type: array
        items:
          type: integer
          minimum: 0
        minItems: 1
        uniqueItems: true
      variants:
        type: array
        items: &id004
          type: string
          pattern: ^[A-Za-z0-9_]+$
        uniqueItems: true
        minItems: 1
      baselines:
        type: array
        items:
          enum:
          - random
          - greedy
        uniqueItems: true
    required:
    - tasks
    - seeds
    - variants
    - baselines
  env:
    type: object
    additionalProperties: false
    properties:
      max_steps:
        type: integer
        minimum: 1
      agent_radius:
        type: number
        exclusiveMinimum: 0
      dt:
        type: number
        exclusiveMinimum: 0
      drag:
        type: number
        minimum: 0
        maximum: 1
      u_range:
        type: number
        exclusiveMinimum: 0
      contact_margin:
        type: number
        minimum: 0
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
    properties:
      go_to_position:
        type: object
        additionalProperties: false
        properties: &id002
          goal:
            type: array
            items: &id001
              type: number
            minItems: 2
            maxItems: 2
            description: goal position in m
          spawn_center:
            type: array
            items: *id001
            minItems: 2
            maxItems: 2
            description: mean start centre in m
          spawn_std:
            type: number
            minimum: 0
          spacing:
            type: number
            exclusiveMinimum: 0
          obstacle_center:
            anyOf:
            - type: array
              items: *id001
              minItems: 2
              maxItems: 2
            - type: 'null'
          obstacle_radius:
            type: number
            exclusiveMinimum: 0
          alpha:
            type: number
            minimum: 0
          d_thresh:
            type: number
            minimum: 0
          reward:
            enum:
            - individual
            - shared
            description: what an agent learns from
          penalty_from:
            enum:
            - centre
            - surface
            description: where Eq. (17)'s obstacle distance is measured from
          train_spawn_std:
            anyOf:
            - type: number
              minimum: 0
            - type: 'null'
            description: start-centre noise in training; null = spawn_std
          eval_max_steps:
            anyOf:
            - type: integer
              minimum: 1
            - type: 'null'
            description: evaluation episode length; null = env.max_steps
          obs_frame:
            enum:
            - world
            - goal
            description: observation frame
          index_feature:
            type: boolean
            description: append the agent index as a feature
        required:
        - goal
        - spawn_center
        - spawn_std
        - spacing
      obstacle_avoidance:
        type: object
        additionalProperties: false
        properties: *id002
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
      hidden:
        type: integer
        minimum: 1
      layers:
        type: integer
        minimum: 1
      dropout:
        type: number
        minimum: 0
        exclusiveMaximum: 1
      head_hidden:
        type: integer
        minimum: 1
      head_layers:
        type: integer
        minimum: 0
      activation:
        enum:
        - relu
        - tanh
        - elu
      self_loops:
        type: boolean
      k:
        type: integer
        minimum: 1
      train_graph:
        enum:
        - knn
        - complete
        description: graph of training and validation
      test_graph:
        enum:
        - knn
        - authors
        description: graph of evaluation
      n_obs:
        enum:
        - 6
        - 7
        description: observation width; 7 with the agent-index feature (index_feature)
      n_actions:
        const: 9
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
    - n_obs
    - n_actions
  train:
    type: object
    additionalProperties: false
    properties:
      episodes:
        type: integer
        minimum: 1
      n_agents:
        type: integer
        minimum: 2
      n_agents_range:
        anyOf:
        - type: 'null'
        - type: array
          items:
            type: integer
            minimum: 2
          minItems: 2
          maxItems: 2
      num_envs:
        type: integer
        minimum: 1
      lr:
        type: number
        exclusiveMinimum: 0
      buffer_capacity:
        type: integer
        minimum: 1
      batch_size:
        type: integer
        minimum: 1
      gamma:
        type: number
        minimum: 0
        maximum: 1
      target_update:
        type: integer
        minimum: 1
      target_update_unit:
        enum:
        - grad_steps
        - env_steps
      eps_start:
        type: number
        minimum: 0
        maximum: 1
      eps_min:
        type: number
        minimum: 0
        maximum: 1
      eps_decay:
        type: number
        minimum: 0
      eps_lag:
        type: integer
        minimum: 0
      exploration:
        enum:
        - per_agent
        - joint
      grad_clip:
        anyOf:
        - type: 'null'
        - type: number
          exclusiveMinimum: 0
      learning_starts:
        type: integer
        minimum: 1
      updates_per_step:
        type: integer
        minimum: 1
      validate_every:
        type: integer
        minimum: 1
      validation_episodes:
        type: integer
        minimum: 1
      validation_seed:
        type: integer
        minimum: 0
      checkpoint:
        enum:
        - best
        - final
      backend:
        enum:
        - pyg
        - dense
      compile:
        type: boolean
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
    - eps_start
    - eps_min
    - eps_decay
    - exploration
    - grad_clip
    - learning_starts
    - updates_per_step
    - validate_every
    - validation_episodes
    - validation_seed
    - backend
    - compile
    - target_update_unit
    - eps_lag
    - checkpoint
  evaluate:
    type: object
    additionalProperties: false
    properties:
      n_agents:
        type: array
        items:
          type: integer
          minimum: 2
        minItems: 1
        uniqueItems: true
      episodes:
        type: integer
        minimum: 1
      seed:
        type: integer
        minimum: 0
      goal_radius:
        type: number
        exclusiveMinimum: 0
      distance_threshold:
        type: number
        exclusiveMinimum: 0
      record_episodes:
        type: integer
        minimum: 0
      hit_radius:
        type: number
        exclusiveMinimum: 0
    required:
    - n_agents
    - episodes
    - seed
    - goal_radius
    - distance_threshold
    - record_episodes
    - hit_radius
  variants:
    type: object
    minProperties: 1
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
        eps_start:
          $ref: '#/properties/train/properties/eps_start'
        eps_min:
          $ref: '#/properties/train/properties/eps_min'
        eps_decay:
          $ref: '#/properties/train/properties/eps_decay'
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
          description: per-task overrides of task keys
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
        train_graph:
          $ref: '#/properties/model/properties/train_graph'
        test_graph:
          $ref: '#/properties/model/properties/test_graph'
        target_update_unit:
          $ref: '#/properties/train/properties/target_update_unit'
        eps_lag:
          $ref: '#/properties/train/properties/eps_lag'
        checkpoint:
          $ref: '#/properties/train/properties/checkpoint'
  ablations:
    type: object
    additionalProperties: false
    properties:
      seeds: *id003
      groups:
        type: object
        additionalProperties:
          type: array
          items: *id004
          uniqueItems: true
          minItems: 1
      run:
        type: array
        items:
          type: string
        uniqueItems: true
        description: groups to run (subset of groups)
    required:
    - seeds
    - groups
    - run
  bench:
    type: object
    additionalProperties: false
    description: Fig. 1 cost microbenchmarks (swarmscale.bench.cost.BenchConfig)
    properties:
      n_agents:
        type: array
        items:
          type: integer
          minimum: 2
        minItems: 1
        uniqueItems: true
      hidden:
        type: array
        items:
          type: integer
          minimum: 1
        minItems: 1
        uniqueItems: true
      k:
        type: array
        items:
          type: integer
          minimum: 1
        minItems: 1
        uniqueItems: true
      layers:
        type: array
        items:
          type: integer
          minimum: 1
        minItems: 1
        uniqueItems: true
      base_n_agents:
        type: integer
        minimum: 2
      tie_head_width:
        type: boolean
      decentralised_n:
        type: array
        items:
          type: integer
          minimum: 2
        minItems: 1
        uniqueItems: true
      max_agents_timed: &id005
        type: integer
        minimum: 1
      batch_agents: *id005
      min_run_time: &id006
        type: number
        exclusiveMinimum: 0
      max_run_time: *id006
      min_repeats: *id005
      rounds: *id005
      warmup:
        type: integer
        minimum: 0
      devices:
        type: array
        items:
          enum:
          - cpu
          - cuda
        minItems: 1
        uniqueItems: true
      seed:
        type: integer
        minimum: 0
  report:
    type: object
    additionalProperties: false
    required:
    - seed
    - n_boot
    - kde_sizes
    - trajectory_sizes
    - claims
    properties:
      seed:
        type: integer
        minimum: 0
      n_boot:
        type: integer
        minimum: 1
      kde_sizes: &id007
        type: array
        items:
          type: integer
          minimum: 2
        minItems: 1
        uniqueItems: true
      trajectory_sizes: *id007
      claims:
        type: string
        minLength: 1
