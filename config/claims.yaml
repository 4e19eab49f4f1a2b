# The paper's claims (Aguzzi et al., AI 2025, 6(11):282; Section 5.3 and
# Insights 1-6 of Section 6) as statistical tests, plus a few checks beyond
# the paper. Evaluated by swarmscale.claims on results/tables/*.parquet and
# written to results/stats/claims.parquet (one row per claim and task).
#
# Keys of a claim:
#   id         unique id; one output row per (id, task)
#   text       the paper's words (quoted) or, for checks beyond the paper, the hypothesis
#   source     where the paper says it
#   tasks      tasks the claim is tested on
#   table      train | eval
#   variant    the policy under test (default: dgql, the paper policy)
#   metric     the column tested
#   test       one of swarmscale.claims.TESTS (see the module docstring)
#   direction  the paper's direction: less | greater (of variant vs reference, or of the trend)
#   alpha      significance level (Holm across all tested rows; some tests also Holm across N)
#   sizes      zero_shot (every evaluated N > N_train) | all | explicit list of N
# Verdicts: significant in the paper's direction -> reproduced; significant in the
# opposite direction (or a functional claim that clearly fails) -> not reproduced;
# otherwise inconclusive; a missing variant/table/column -> not tested (with the reason).

defaults:
  alpha: 0.05
  variant: dgql
  sizes: zero_shot

claims:
  # ---------------------------------------------------------------- (a) functional at every N
  - id: a1_functional_vs_random
    text: >-
      "DGQL policies trained on ten agents transfer functionally to larger teams
      across the tested sizes (15-29 agents, i.e., about 1.5-3 times the training),
      preserving coordinated behavior"; Insight 1: "GNN-based policies exhibit near
      zero-shot scalability, enabling functional coordination in swarms larger than
      the training size without retraining."
    source: Section 5.3; Insight 1
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: paired_per_n
    against: {variant: random}   # same start states: paired per (task, n_agents, episode)
    alternative: one-sided       # one-sided Wilcoxon signed-rank per N, Holm across N
    direction: less              # DGQL ends closer to the goal than random actions
    require: all_sizes           # the claim holds only if it holds at every N
    alpha: 0.05

  - id: a2_functional_vs_start
    text: >-
      "Our results show that the swarms did not collapse into complete disarray when
      the agent count increased. Agents generally maintained goal-oriented behavior"
      (Insight 1): at every N the swarm ends closer to the goal than it started.
    source: Section 5.3; Insight 1
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: paired_per_n
    against: {column: initial_distance}
    alternative: one-sided
    direction: less
    require: all_sizes
    alpha: 0.05

  # ---------------------------------------------------------------- (b) monotone degradation
  - id: b_distance_increases_with_n
    text: >-
      "For the Go to Position task, terminal distance increases monotonically with
      swarm size across the evaluated configurations (15, 20, 25, and 29 agents)";
      "the center panel reveals increasing average distances to the goal as the swarm
      size grows"; Insight 2: "the efficiency of the learned coordination policy
      degrades monotonically as the swarm size deviates from the training size."
    source: Section 5.3.2; Insight 2
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: trend_over_n           # Page's L (seeds = blocks, sizes ordered) + Spearman rho, seed-cluster bootstrap CI
    direction: greater
    alpha: 0.05

  # ---------------------------------------------------------------- (c) near-zero collisions
  # "Near zero": mean obstacle collisions per episode (over seeds, then tested over
  # episodes) <= threshold at every N; one-sided t-test of mean < threshold per N,
  # Holm across N. The paper's count (centre distance <= R) cannot fire for a solid
  # obstacle of radius R, so the verdict rests on the contact count (c1); the paper
  # count (c2) is reported beside it.
  - id: c1_near_zero_contacts
    text: >-
      "In the Obstacle Avoidance task, the box plots show near-zero collisions across
      all swarm sizes, indicating successful obstacle avoidance behavior"; Insight 1:
      "Figure 5, right panel shows near-zero collisions". Tested on the contact count
      (centre distance <= R + agent radius + margin); the verdict rests on this row.
    source: Section 5.3; Section 5.3.2; Insights 1 and 6
    tasks: [obstacle_avoidance]
    table: eval
    metric: obstacle_contacts
    test: near_zero_per_n
    threshold: 1.0               # mean collisions per episode counted as "near zero"
    direction: less
    require: all_sizes
    verdict_basis: true
    alpha: 0.05

  - id: c2_near_zero_paper_count
    text: >-
      Same claim as c1 on the paper's count, pairs (i, t) with ||p_i^t - o|| <= R
      ("obstacle-collision frequency", Section 5.2). Reported for comparison only:
      with a solid obstacle it fires only when VMAS's soft contact lets an agent
      centre sink more than one agent radius into the obstacle.
    source: Section 5.2; Section 5.3.2
    tasks: [obstacle_avoidance]
    table: eval
    metric: obstacle_collisions
    test: near_zero_per_n
    threshold: 1.0
    direction: less
    require: all_sizes
    verdict_basis: false
    alpha: 0.05

  # ---------------------------------------------------------------- (d) acceleration beyond 2 x N_train
  - id: d_degradation_accelerates
    text: >-
      Insight 6: "The rate of efficiency loss accelerates once the swarm exceeds
      roughly twice the training population"; "with a sharper increase once exceeding
      twice the training size" (Section 5.3.2).
    source: Section 5.3.2; Insight 6; Section 6.1
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: hinge                  # MixedLM y ~ n + max(0, n - knot) + (1 | seed), one-sided on the hinge slope
    knot: 20                     # 2 x N_train
    direction: greater
    alpha: 0.05

  # ---------------------------------------------------------------- (e) learning onset
  # Onset per seed = first episode after which the 20-episode trailing mean of the
  # collective return stays at or above the midpoint between its initial and final
  # level (swarmscale.stats.learning_onset). Equivalence test (TOST with one-sided
  # Wilcoxon signed-rank tests against both band edges): reproduced if the per-seed
  # onsets lie significantly inside [paper_value - tolerance, paper_value + tolerance].
  - id: e1_learning_onset_go_to_position
    text: >-
      "For the Go to Position task, learning becomes evident after approximately 100
      episodes"
    source: Section 5.3.1
    tasks: [go_to_position]
    table: train
    metric: collective_return
    test: learning_onset
    paper_value: 100
    tolerance: 75                # band [25, 175] episodes
    window: 20
    direction: equivalent
    alpha: 0.05

  - id: e2_learning_onset_obstacle
    text: >-
      "whereas the Obstacle Avoidance task requires around 800 episodes to achieve
      comparable performance"
    source: Section 5.3.1
    tasks: [obstacle_avoidance]
    table: train
    metric: collective_return
    test: learning_onset
    paper_value: 800
    tolerance: 200               # band [600, 1000] episodes
    window: 20
    direction: equivalent
    alpha: 0.05

  - id: e3_return_increases
    text: >-
      "In both tasks, a clear downward trend in the average loss and a corresponding
      upward trend in the cumulative reward are observed, which indicates effective
      learning." (reward part)
    source: Section 5.3.1; Figure 4
    tasks: [go_to_position, obstacle_avoidance]
    table: train
    metric: collective_return
    test: trend_over_episodes    # per-seed Spearman rho vs episode, one-sample Wilcoxon over seeds
    direction: greater
    alpha: 0.05

  - id: e4_loss_decreases
    text: >-
      "In both tasks, a clear downward trend in the average loss ... [is] observed"
      (loss part)
    source: Section 5.3.1; Figure 4
    tasks: [go_to_position, obstacle_avoidance]
    table: train
    metric: td_loss
    test: trend_over_episodes
    direction: less
    alpha: 0.05

  - id: e5_obstacle_variability_shrinks
    text: >-
      "the reward for the Obstacle Avoidance task exhibits greater variability,
      particularly during the mid-training phase ... Nonetheless, the eventual
      reduction in standard deviation indicates that the model learns to balance
      these competing objectives effectively."
    source: Section 5.3.1; Figure 4
    tasks: [obstacle_avoidance]
    table: train
    metric: collective_return
    test: variability_shrinks    # across-seed SD per episode: last 10% of episodes < mid window
    mid_window: [0.4, 0.6]       # fraction of training episodes
    late_fraction: 0.1
    direction: less
    alpha: 0.05

  # ---------------------------------------------------------------- (f) wider berth
  - id: f_wider_berth_to_obstacle
    text: >-
      "as the swarm size increases, the spatial distribution shifts to give
      progressively wider berth to the obstacle area, suggesting a stronger emphasis
      on collision avoidance relative to goal-seeking behavior"; Insight 3: "the agents
      increasingly prioritized avoiding the obstacle over reaching the goal in larger
      swarms"; Insight 4 (safety-efficiency trade-off).
    source: Section 5.3.2; Insights 3 and 4; Figures 6 and 7
    tasks: [obstacle_avoidance]
    table: eval
    metric: mean_min_obstacle_distance
    test: trend_over_n
    direction: greater
    alpha: 0.05

  # ---------------------------------------------------------------- (g) dispersion
  # Raw dispersion (mean distance to the centroid at the last step) is what the KDE
  # panels show; it grows like sqrt(N) for any packing of fixed spacing, so g2 also
  # tests dispersion / sqrt(N), i.e. whether formations are looser than packing alone
  # explains. The paper's visual claim is g1.
  - id: g1_more_dispersed_raw
    text: >-
      "For the Go to Position task (top row), formations are more compact at smaller
      team sizes and become progressively more dispersed as the swarm size increases";
      Insight 3: "degradation manifested primarily as less efficient convergence and
      more dispersed formations". Raw dispersion.
    source: Section 5.3.2; Insight 3; Figure 6
    tasks: [go_to_position]
    table: eval
    metric: dispersion
    normalise: none
    test: trend_over_n
    direction: greater
    alpha: 0.05

  - id: g2_more_dispersed_per_sqrt_n
    text: >-
      Same claim as g1 on dispersion / sqrt(N): formations looser than a fixed-spacing
      packing of N agents would be.
    source: Section 5.3.2; Insight 3
    tasks: [go_to_position]
    table: eval
    metric: dispersion
    normalise: sqrt_n
    test: trend_over_n
    direction: greater
    alpha: 0.05

  # ---------------------------------------------------------------- (h) beyond the paper
  - id: h1_dgql_vs_greedy
    text: >-
      Beyond the paper: at each N, DGQL ends closer to the goal than the greedy
      (move-straight-to-goal) baseline. Two-sided paired Wilcoxon per N, Holm across N;
      A12 = P(DGQL distance > greedy distance).
    source: beyond the paper
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: paired_per_n
    against: {variant: greedy}
    alternative: two-sided
    direction: less
    require: all_sizes
    alpha: 0.05

  - id: h2_dgql_vs_mlp
    text: >-
      Beyond the paper: at each N, DGQL (GNN) ends closer to the goal than the
      same Q-learning with an MLP on the agent's own observation (variant mlp).
      Two-sided paired Wilcoxon per N, Holm across N.
    source: beyond the paper; Insight 1 ("The GNN's ability to process variable-sized
      neighborhood graphs seems key to this basic generalization")
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: paired_per_n
    against: {variant: mlp}
    alternative: two-sided
    direction: less
    require: all_sizes
    alpha: 0.05

  - id: i_receptive_field_limits_scaling
    text: >-
      Insight 5: "The fixed neighborhood definition (k-nearest) and GNN receptive
      field (K-hop) might limit scalability". Tested as: a variant with a larger
      neighbourhood or receptive field degrades more slowly with N than dgql (per-seed
      OLS slope of terminal distance on N, one-sided Mann-Whitney, Holm across variants).
    source: Insight 5; Section 6.2
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: slope_vs_variants
    variants: [k8, layers2, layers3]  # ablation variants (config ablations.groups); absent ones are skipped
    direction: less              # the variant's slope is smaller than dgql's
    alpha: 0.05
