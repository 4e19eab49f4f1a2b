# The decisive study: the paper study with the seeds its own power analysis asks for,
# capped by a stated budget, plus the variants that answer "DGQL vs mlp" and "is GAT the
# weak choice?". Merged on top of config/config.yaml like the other profiles:
#   snakemake --cores 2 --workflow-profile workflow/profiles/default --configfile config/decisive.yaml
#
# Seeds, from the power analysis (claims.parquet's seeds_needed: power 0.8 at each claim's
# stated min_effect, alpha / m, at the per-seed variance of the last decisive run, 16 seeds at
# 902e0d9): e3 (return rises) 7 on both tasks; e4 (loss falls, Go-to-Position) 7;
# e34 (effective learning) 9 / 20; f (wider berth) 16; e2 (onset ~800) 18; g2 20; e5 21;
# e4 (Obstacle Avoidance) 63; e1 89; h1 / h2 (DGQL vs greedy / vs mlp) 130-347; b, g1 123-569.
# Budget: the whole profile in 60 minutes of the 2-core machine (issue 24). The six trainings
# are 83 % of its CPU and cost about linearly in seeds: 16 seeds took 70 min 53 s (7450
# CPU-s; docs/PERFORMANCE.md, "The decisive profile"), which no scheduling brings under 60
# minutes (62 minutes of CPU on two cores). The budget caps the seeds at 12: every row whose
# power analysis asks for at most 12 seeds (e3, e4 Go-to-Position, e34 Go-to-Position) keeps
# its power; f, e34 Obstacle Avoidance, e2, e5 and g2 (16-21) need more than the budget buys,
# and claims.parquet's undecided_why says so per row.
#
# The paper study is nested inside: seeds 0-7 and the first 32 episodes are exactly the
# paper study's (same training seeds, same episode seeds), and claims.parquet gives each
# claim's verdict on that subset (verdict_nested) beside the decisive one.

results: results/decisive  # its own outputs, beside the paper study's

study:
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]  # 12 per variant: the budget's cap (above)
  variants: [dgql, mlp, sum]  # the paper policy, no communication, and the best message-passing
                              # variant of the last full run (sum), all at the same seeds

evaluate:
  episodes: 32             # the paper study's episodes: more would not decide a row at budget
  mcap_episodes: 4         # trajectories for viewing: the first 4 episodes of every job

ablations:
  groups:                  # compared with dgql at every N and in the slope beyond 2 N_train
    decisive: [dgql, mlp, sum]  # does message passing earn its cost? is GAT the weak choice?
  run: [decisive]          # the comparison of the main variants, no extra training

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
  nested_seeds: [0, 1, 2, 3, 4, 5, 6, 7]  # the paper study inside this one
  nested_episodes: 32                      # (its 32 episodes)
