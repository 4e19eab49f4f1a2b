"""The world: VMAS swarm scenarios and the environments that step them.

Nothing here knows about learning; ``sim`` imports nothing of ours but
:mod:`swarmscale.config`.
"""
