# The paper study plus the ablations that test the paper's own insights:
# communication (dgql vs mlp: does message passing earn its cost?) and the
# neighbourhood k and receptive field K of Insight 5. The aggregator, scale and
# protocol groups are left out: a fraction of the full DAG (docs/PERFORMANCE.md has per-job times).
#   snakemake --cores 2 --configfile config/paper_core.yaml
ablations:
  run: [communication, neighbours, layers]
