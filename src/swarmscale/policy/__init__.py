"""The network and every way to run it: graphs, the PyG Q-network, its dense
forms, decentralised execution, the non-learned baselines and checkpoints."""
