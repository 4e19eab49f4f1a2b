"""Measurements of the package's own cost.

The Fig. 1 inference-cost grid (:mod:`.cost`, its fits in :mod:`.cost_fit`),
the training bench (:mod:`.train`) and the evaluation bench (:mod:`.eval`), on
the timing harness of :mod:`.timing`. ``swarmscale bench NAME`` (:mod:`swarmscale.cli`)
runs each.
"""
