# The paper's claims (Aguzzi et al., AI 2025, 6(11):282; Section 5.3 and
# Insights 1-6 of Section 6) as statistical tests, plus a few checks beyond
# the paper. Evaluated by swarmscale.analysis.claims on results/tables/*.parquet and
# written to results/stats/claims.parquet (one row per claim, task and role).
#
# Keys of a claim:
#   id         unique id; one output row per (id, task, role)
#   text       the paper's words (quoted) or, for checks beyond the paper, the hypothesis
#   source     where the paper says it
#   family     Holm family (default: the id). One family per paper claim, across its
#              tasks and roles; the checks beyond the paper share "exploratory"
#   tasks      tasks the claim is tested on
#   table      train | eval
#   variant    the policy under test (default: dgql, the paper policy)
#   metric     the column tested
#   test       one of swarmscale.analysis.claim_tests.TESTS (see that module's docstring)
#   direction  the paper's direction: less | greater (of variant vs reference, or of the trend)
#   alpha      family-wise significance level
#   sizes      zero_shot (every evaluated N > N_train) | all | explicit list of N
#   require    per_n only: all_sizes (the claim must hold at every N; intersection-union,
#              no adjustment across N) | any_size (Holm across N)
#   controls   geometry: add the greedy baseline as a negative control, the paired
#              difference variant - greedy, and an equivalence row (two one-sided tests
#              that the difference lies inside +-margin); claims about change with N
#   margin     with controls: the equivalence margin of the difference, in the effect's
#              units, and margin_reason: the physical size it is (never fitted to data)
#   min_effect the smallest effect worth detecting, in the effect's units (a late / mid
#              ratio for variability_shrinks), and min_effect_reason; seeds_needed is the
#              seeds for power 0.8 at it (learning_onset: its band is the stated effect)
#   kind       observation (the paper's words about a curve) | inference (what the paper
#              concludes from it, tested where the confound cannot act); inference: the id
#              of the row that tests an observation's inference
#   figures    the figures that illustrate the claim (names of
#              swarmscale.analysis.figures.registry.FIGURES); each figure's caption
#              lists the verdicts of the claims that name it
# The unit of every test on learned policies is the training seed (seeds x episodes
# crossed, see swarmscale.analysis.stats.crossed_contrast); the deterministic greedy baseline
# has only its episodes.
# Verdicts of a claim row: reproduced (significant in the paper's direction after Holm in
# its family; with controls, the paired difference to greedy is significant too: beyond
# geometry); explained by geometry (it holds, greedy shows it, and the difference is
# equivalent to 0 within the margin); less than geometry (it holds, but the difference is
# significant the other way); geometry not ruled out (it holds, the difference is neither
# significant nor equivalent, or the control is missing); not reproduced (significant in
# the opposite direction after the same Holm step); underpowered by design (the test's
# smallest attainable p exceeds alpha / family size); inconclusive; not tested (the data
# lack the variant, table, column or sizes; the reason is given).
#
# Margins and smallest effects in metres per agent are one physical size: half the rise
# per agent of the packing floor (the least mean goal distance N discs of radius 0.05 m
# can have, swarmscale.analysis.packing) over N = 15..30, 0.0038 m/agent, so 0.0019. A
# policy-made trend smaller than half of what pure crowding makes is geometry-sized;
# tests/analysis/test_claims.py recomputes it from packing.py.

# Seeds whose training diverged: flagged in every row that holds them (never dropped),
# and the verdicts recomputed without them (verdict_without_flagged).
diverged_seeds:
  metric: terminal_distance
  sizes: train               # at N_train: the distribution the seed was trained on
  threshold: 3.5             # modified z-score (Iglewicz and Hoaglin 1993)
  min_gap: 0.3               # and at least three goal radii (0.3 m) from the median seed
  direction: greater         # ending farther from the goal is worse
  reason: >-
    A seed that ends far from the goal at the very swarm size it was trained on did not
    learn the task (its run diverged), whatever it does at other sizes. The modified
    z-score (median and MAD, so the seed cannot hide itself in the spread it makes) above
    3.5 is Iglewicz and Hoaglin's outlier rule; the 0.3 m floor (three goal radii) keeps
    a merely worse seed of a right-skewed spread (seeds that agree to a few centimetres,
    one 0.2 m behind) from reading as a diverged one.

defaults:
  alpha: 0.05
  variant: dgql
  sizes: zero_shot
  baselines: [random, greedy]  # policies without training: compared through their per-episode mean

claims:
  # ---------------------------------------------------------------- (a) functional at every N
  - id: a1_functional_vs_random
    figures: [fig5_scaling, fig_zero_shot]
    family: a_functional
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
    test: per_n
    against: {variant: random}   # the random baseline's mean over its seeds, per (N, episode)
    alternative: one-sided
    direction: less              # DGQL ends closer to the goal than random actions
    require: all_sizes           # the claim holds only if it holds at every N
    min_effect: 0.1              # m
    min_effect_reason: one goal radius (0.1 m); a smaller gain over random is not "functional"

  - id: a2_functional_vs_start
    figures: [fig5_scaling]
    family: a_functional
    text: >-
      "Our results show that the swarms did not collapse into complete disarray when
      the agent count increased. Agents generally maintained goal-oriented behavior"
      (Insight 1): at every N the swarm ends closer to the goal than it started.
    source: Section 5.3; Insight 1
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: per_n
    against: {column: initial_distance}
    alternative: one-sided
    direction: less
    require: all_sizes
    min_effect: 0.1              # m
    min_effect_reason: one goal radius (0.1 m) closer than the start

  # ---------------------------------------------------------------- (b) monotone degradation
  - id: b_distance_increases_with_n
    figures: [fig5_scaling, fig_zero_shot]
    family: b_degradation
    text: >-
      "For the Go to Position task, terminal distance increases monotonically with
      swarm size across the evaluated configurations (15, 20, 25, and 29 agents)";
      "the center panel reveals increasing average distances to the goal as the swarm
      size grows"; Insight 2: "the efficiency of the learned coordination policy
      degrades monotonically as the swarm size deviates from the training size."
      Tested as a positive slope of terminal distance on N.
    source: Section 5.3.2; Insight 2
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: trend_over_n           # OLS slope on N, crossed seeds x episodes variance + shared per-N part
    controls: geometry           # the packing floor of N discs rises with N for any policy
    direction: greater
    margin: 0.0019               # m per agent
    margin_reason: half the packing floor's rise per agent (0.0038 m/agent over N = 15..30)
    min_effect: 0.0019           # m per agent
    min_effect_reason: the margin; a policy-made slope of half the packing floor's

  # ---------------------------------------------------------------- (c) near-zero collisions
  # "Near zero": mean obstacle collisions per episode below the threshold at every N
  # (one-sided, intersection-union across N). The paper's count (centre distance <= R)
  # does fire with a solid obstacle: VMAS contacts are soft, so fast agents sink more
  # than their radius into it (a few agent-steps per episode). The verdict rests on the
  # contact count c1, which counts every touch; c2 is the paper's count beside it.
  - id: c1_near_zero_contacts
    figures: [fig5_scaling]
    family: c_near_zero
    text: >-
      "In the Obstacle Avoidance task, the box plots show near-zero collisions across
      all swarm sizes, indicating successful obstacle avoidance behavior"; Insight 1:
      "Figure 5, right panel shows near-zero collisions". Tested on the contact count
      (centre distance <= R + agent radius + margin); the verdict rests on this row.
    source: Section 5.3; Section 5.3.2; Insights 1 and 6
    tasks: [obstacle_avoidance]
    table: eval
    metric: obstacle_contacts
    test: per_n
    against: {threshold: 1.0}    # mean agent-steps in contact per episode counted as "near zero"
    direction: less
    require: all_sizes
    verdict_basis: true
    min_effect: 0.5              # agent-steps per episode
    min_effect_reason: half the "near zero" threshold of one agent-step per episode

  - id: c2_near_zero_paper_count
    figures: [fig5_scaling]
    family: c_near_zero
    text: >-
      Same claim as c1 on the paper's count, pairs (i, t) with ||p_i^t - o|| <= R
      ("obstacle-collision frequency", Section 5.2). It fires when VMAS's soft contact
      lets an agent centre sink more than one agent radius into the solid obstacle.
    source: Section 5.2; Section 5.3.2
    tasks: [obstacle_avoidance]
    table: eval
    metric: obstacle_collisions
    test: per_n
    against: {threshold: 1.0}
    direction: less
    require: all_sizes
    verdict_basis: false
    min_effect: 0.5
    min_effect_reason: half the "near zero" threshold of one agent-step per episode

  # ---------------------------------------------------------------- (d) acceleration beyond 2 x N_train
  - id: d_degradation_accelerates
    figures: [fig5_scaling, fig_zero_shot]
    family: d_acceleration
    text: >-
      Insight 6: "The rate of efficiency loss accelerates once the swarm exceeds
      roughly twice the training population"; "with a sharper increase once exceeding
      twice the training size" (Section 5.3.2). Tested as a slope change at the knot
      beyond what a smooth convex (quadratic) curve explains.
    source: Section 5.3.2; Insight 6; Section 6.1
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: acceleration           # coefficient of max(0, N - knot) in y ~ 1 + N + N^2 + max(0, N - knot)
    knot: 20
    knot_reason: >-
      2 x N_train = 20, fixed before seeing the data: the paper places the change at
      "twice the training population" (Insight 6) and compares 15/20 with 25/29 agents.
      A knot fitted to the data would make the test anticonservative.
    controls: geometry
    direction: greater
    margin: 0.0019               # m per agent (slope change at the knot)
    margin_reason: >-
      a slope change of half the packing floor's rise per agent (0.0038 m/agent): an
      acceleration smaller than that is crowding-sized
    min_effect: 0.0019
    min_effect_reason: the margin

  # ---------------------------------------------------------------- (e) training
  # Onset per seed from the greedy validation return (fixed validation starts, so
  # falling epsilon cannot move it): the first validation point after which the
  # 3-point centred mean stays at or above half the way from the initial to the final
  # level for `window` episodes (swarmscale.analysis.stats.learning_onset, docs/METRICS.md).
  # Reproduced if the median onset lies inside [paper_value - tolerance, paper_value +
  # tolerance] by two exact sign tests; the band's upper edge is clipped to the latest
  # onset the training length can show (last validation episode - window).
  - id: e1_learning_onset_go_to_position
    figures: [fig4_training]
    family: e1_onset
    text: >-
      "For the Go to Position task, learning becomes evident after approximately 100
      episodes"
    source: Section 5.3.1
    tasks: [go_to_position]
    table: train
    metric: val_return
    test: learning_onset
    paper_value: 100
    tolerance: 75                # band [25, 175] episodes
    window: 50                   # episodes the smoothed curve must stay above the level
    threshold_fraction: 0.5
    smooth: 3
    sensitivity: {window: [20, 50, 100], threshold_fraction: [0.25, 0.5, 0.75]}
    direction: equivalent

  - id: e2_learning_onset_obstacle
    figures: [fig4_training]
    family: e2_onset
    text: >-
      "whereas the Obstacle Avoidance task requires around 800 episodes to achieve
      comparable performance"
    source: Section 5.3.1
    tasks: [obstacle_avoidance]
    table: train
    metric: val_return
    test: learning_onset
    paper_value: 800
    tolerance: 200               # band [600, 1000], clipped to the latest attainable onset (949)
    window: 50
    threshold_fraction: 0.5
    smooth: 3
    sensitivity: {window: [20, 50, 100], threshold_fraction: [0.25, 0.5, 0.75]}
    direction: equivalent

  - id: e3_return_increases
    figures: [fig4_training]
    family: e34_trends
    kind: observation
    inference: e34_effective_learning
    text: >-
      "In both tasks, a clear downward trend in the average loss and a corresponding
      upward trend in the cumulative reward are observed, which indicates effective
      learning." (reward part)
    source: Section 5.3.1; Figure 4
    tasks: [go_to_position, obstacle_avoidance]
    table: train
    metric: collective_return
    test: trend_over_episodes    # per-seed Spearman rho vs episode, exact sign test over seeds
    direction: greater
    min_effect: 0.3              # Spearman rho
    min_effect_reason: a moderate monotone trend (rho 0.3) per seed

  - id: e4_loss_decreases
    figures: [fig4_training]
    family: e34_trends
    kind: observation
    inference: e34_effective_learning
    text: >-
      "In both tasks, a clear downward trend in the average loss ... [is] observed"
      (loss part)
    source: Section 5.3.1; Figure 4
    tasks: [go_to_position, obstacle_avoidance]
    table: train
    metric: td_loss
    test: trend_over_episodes
    direction: less
    min_effect: 0.3
    min_effect_reason: a moderate monotone trend (rho 0.3) per seed

  - id: e34_effective_learning
    figures: [fig4_training]
    family: e34_inference
    kind: inference
    text: >-
      "... which indicates effective learning" (the inference the paper draws from e3 and
      e4). The training return rises as epsilon falls whether or not the policy improves,
      and the TD loss moves with the data it is fitted on, so the inference is tested on
      the greedy validation return from fixed validation starts, which epsilon cannot move:
      per seed, its Spearman rho with the training episode.
    source: Section 5.3.1; Figure 4
    tasks: [go_to_position, obstacle_avoidance]
    table: train
    metric: val_return
    test: trend_over_episodes
    direction: greater
    min_effect: 0.3
    min_effect_reason: a moderate monotone improvement (rho 0.3) of the greedy policy per seed

  - id: e5_obstacle_variability_shrinks
    figures: [fig4_training]
    family: e5_variability
    text: >-
      "the reward for the Obstacle Avoidance task exhibits greater variability,
      particularly during the mid-training phase ... Nonetheless, the eventual
      reduction in standard deviation indicates that the model learns to balance
      these competing objectives effectively." Tested on the greedy validation return
      (falling epsilon cannot shrink it), per seed: the robust SD of its first differences
      (a learning step or a drift inside a window does not count) late vs mid-training.
    source: Section 5.3.1; Figure 4
    tasks: [obstacle_avoidance]
    table: train
    metric: val_return
    test: variability_shrinks    # per-seed log SD ratio, exact sign test over seeds
    mid_window: [0.4, 0.6]       # fraction of the validation points
    late_window: [0.8, 1.0]      # same length as mid_window
    direction: less
    min_effect: 0.67             # late / mid variability ratio
    min_effect_reason: a third less point-to-point variability late than mid-training

  # ---------------------------------------------------------------- (f) wider berth
  - id: f_wider_berth_to_obstacle
    figures: [fig6_kde, fig7_trajectories]
    family: f_berth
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
    controls: geometry           # a wider start grid passes the obstacle farther out by itself
    direction: greater
    margin: 0.0019               # m per agent
    margin_reason: half the packing floor's rise per agent (0.0038 m/agent over N = 15..30)
    min_effect: 0.0019
    min_effect_reason: the margin

  # ---------------------------------------------------------------- (g) dispersion
  # Raw dispersion (mean distance to the centroid at the last step) is what the KDE
  # panels show; it grows like sqrt(N) for any packing of fixed spacing, so g2 also
  # tests dispersion / sqrt(N). Both carry the greedy control.
  - id: g1_more_dispersed_raw
    figures: [fig6_kde]
    family: g_dispersion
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
    controls: geometry
    direction: greater
    margin: 0.0019               # m per agent
    margin_reason: >-
      half the packing's rise per agent (the mean centroid distance of the densest packing
      of N discs rises 0.0038 m/agent over N = 15..30, like the packing floor)
    min_effect: 0.0019
    min_effect_reason: the margin

  - id: g2_more_dispersed_per_sqrt_n
    figures: [fig6_kde]
    family: g_dispersion
    text: >-
      Same claim as g1 on dispersion / sqrt(N): formations looser than a fixed-spacing
      packing of N agents would be.
    source: Section 5.3.2; Insight 3
    tasks: [go_to_position]
    table: eval
    metric: dispersion
    normalise: sqrt_n
    test: trend_over_n
    controls: geometry
    direction: greater
    margin: 0.0004               # m / sqrt(agent) per agent
    margin_reason: g1's margin per sqrt(N) at the middle of the range, 0.0019 / sqrt(22.5)
    min_effect: 0.0004
    min_effect_reason: the margin

  # ---------------------------------------------------------------- (h, i) beyond the paper
  - id: h1_dgql_vs_greedy
    figures: [fig_zero_shot]
    family: exploratory
    text: >-
      Beyond the paper: at each N, DGQL ends closer to the goal than the greedy
      (move-straight-to-goal) baseline. Two-sided per N on the paired difference,
      intersection-union across N.
    source: beyond the paper
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: per_n
    against: {variant: greedy}
    alternative: two-sided
    direction: less
    require: all_sizes
    min_effect: 0.1              # m
    min_effect_reason: one goal radius (0.1 m)

  - id: h2_dgql_vs_mlp
    figures: [fig_zero_shot]
    family: exploratory
    text: >-
      Beyond the paper: at each N, DGQL (GNN) ends closer to the goal than the
      same Q-learning with an MLP on the agent's own observation (variant mlp).
      Two-sided per N, two samples of seeds on shared episodes, intersection-union
      across N.
    source: beyond the paper; Insight 1 ("The GNN's ability to process variable-sized
      neighborhood graphs seems key to this basic generalization")
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: per_n
    against: {variant: mlp}      # a learned variant: its own seeds, never paired by seed number
    alternative: two-sided
    direction: less
    require: all_sizes
    min_effect: 0.1              # m
    min_effect_reason: one goal radius (0.1 m)

  - id: i_receptive_field_limits_scaling
    figures: [fig_ablation]
    family: exploratory
    text: >-
      Insight 5: "The fixed neighborhood definition (k-nearest) and GNN receptive
      field (K-hop) might limit scalability". Tested as: a variant with a larger
      neighbourhood or receptive field degrades more slowly with N than dgql (slope
      of terminal distance on N, two samples of seeds, Holm across variants).
    source: Insight 5; Section 6.2
    tasks: [go_to_position, obstacle_avoidance]
    table: eval
    metric: terminal_distance
    test: slope_vs_variants
    variants: [k8, layers2, layers3]  # ablation variants (config ablations.groups); absent ones are skipped
    direction: less              # the variant's slope is smaller than dgql's
    min_effect: 0.0019           # m per agent
    min_effect_reason: half the packing floor's rise per agent (0.0038 m/agent)
