# The paper study plus the no-communication ablation, without the other
# ablation groups: about an hour on 2 cores instead of three.
#   snakemake --cores 2 --configfile config/paper_core.yaml
ablations:
  run: [communication]     # dgql vs mlp: does message passing earn its cost?
