"""Measurements: the Fig. 1 inference-cost grid (:mod:`.cost`), the training
bench (:mod:`.train`) and the evaluation bench (:mod:`.eval`)."""
