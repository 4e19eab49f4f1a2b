"""DGQL, the learning algorithm.

Replay, the generic fused gradient step, the flat optimiser, the inductor
compile helper and the seed-stacked training loop.
"""
