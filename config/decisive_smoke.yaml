# The decisive profile at smoke size (tests): layered after the decisive and smoke configs,
#   snakemake --cores 2 --configfile config/decisive.yaml config/smoke.yaml config/decisive_smoke.yaml
# so the profile's three main variants, its ablation group of main variants, the nested
# study and the short MCAP files run in minutes, on one task. The compiled learning step
# is the smoke run's to test; here training runs eager.

results: results/decisive_smoke

study:
  tasks: [go_to_position]  # one task: the profile's wiring is the same for both

train:
  compile: false           # eager: the smoke run covers the compiled path
  episodes: 8              # half the smoke's: what runs here is the profile's wiring
  validate_every: 4        # still validated twice

evaluate:
  mcap_episodes: 2         # of the smoke's 4 episodes

ablations:
  run: [decisive]          # the profile's group, not the smoke's

report:
  nested_seeds: [0]        # the smoke's first seed
  nested_episodes: 2       # and its first two episodes
