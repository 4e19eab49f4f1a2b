"""The network and every way to run it.

Graphs, the PyG Q-network, its dense forms, decentralised execution, the
non-learned baselines and checkpoints. Nothing here imports the learner or
the evaluation: a checkpoint runs without them.
"""
