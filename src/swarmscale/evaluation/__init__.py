"""Zero-shot evaluation: one entry point over sizes, policies and seeds, the
per-episode metrics, and trajectories as MCAP (Foxglove SDK)."""
