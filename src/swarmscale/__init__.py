"""swarmscale: zero-shot scaling benchmark for GNN swarm policies (DGQL)."""

__version__ = "0.1.0"
