"""Zero-shot evaluation.

One entry point over sizes, policies and seeds
(:func:`swarmscale.evaluation.evaluate.evaluate_group`), the per-episode
metrics, and trajectories as MCAP (Foxglove SDK).
"""
