# The decisive study: the paper study with the seeds its own power analysis asks for,
# capped by a stated budget, plus the variants that answer "DGQL vs mlp" and "is GAT the
# weak choice?". Merged on top of config/config.yaml like the other profiles:
#   snakemake --cores 2 --workflow-profile workflow/profiles/default --configfile config/decisive.yaml
#
# Seeds, from the power analysis of the paper study (8 seeds, 32 episodes, at 41a4460:
# claims.parquet's seeds_needed, power 0.8 at each claim's stated min_effect, alpha / m):
#   e3 (return rises, Obstacle Avoidance) 16; e2 (onset ~800) 28; f (wider berth) 34;
#   e34 (effective learning, OA) 51; e5 (variability shrinks) 58; e4 (loss falls) ~100;
#   e1 (onset ~100) 106. Rows that no number of seeds decides at 32 episodes (the
#   episode and shared per-N parts of the variance alone are too large): b, d, g1 and the
#   per-N rows a1 / a2 at 0.1 m (decided already: their effects are 1.3-2.6 m) and h1.
# Budget: the whole profile in 60 minutes of the 2-core machine. Measured (docs/PERFORMANCE.md,
# "The decisive profile"): three variants x 16 seeds take 70 min 53 s, 7450 CPU-s, of which
# the six 16-seed trainings are 6180 (888-1228 CPU-s each); 60 minutes would hold at about 12
# seeds (estimate). The profile keeps 16, past the budget, because the power analysis asks
# for them (e3 on Obstacle Avoidance: 16) and the measured run shows what they decide; the
# rows still undecided say in claims.parquet (undecided_why) how many seeds or episodes
# they would need.
#
# The paper study is nested inside: seeds 0-7 and the first 32 episodes are exactly the
# paper study's (same training seeds, same episode seeds), and claims.parquet gives each
# claim's verdict on that subset (verdict_nested) beside the decisive one.

results: results/decisive  # its own outputs, beside the paper study's

study:
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]  # 16 per variant (above)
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
