"""The per-seed training rule (scale-aware variants) runs through its adapter.

The smoke study has no scale-aware variant, so without this test the rule
``train_seed`` would only ever run in the full paper study. The variant's training N
range here is [10, 10] instead of the paper's [5, 15]: the rule, its adapter and the
compiled scale-aware learner are the same, but each drawn N costs inductor
compilations of its own (about three graphs per size, tens of seconds on a cold
cache), so one size keeps the test at the cost of one compile, and its N is the smoke
study's N_train. Its k is the smoke ablation ``k3``'s and it waits for the session's smoke
run when the session builds one (``smoke_graphs``): three of its four graphs (acting,
gradient step, validation) are then the smoke run's ``k3`` graphs, loaded from inductor's
cache instead of compiled again (the per-batch target forward of the scale-aware learner is
its own). Drawing N from
a wider range, per seed and per episode, is the unit tests' (``tests/learn/test_train.py``,
``n_agents_range=(3, 5)`` and ``(3, 6)``).
"""

import pandas as pd
import pytest

from conftest import copy_workflow, snakemake

pytestmark = pytest.mark.e2e

SCALE = """
variants:
  scale_aware: {n_agents_range: [10, 10], k: 3}
ablations:
  seeds: [1]
  groups: {scale: [dgql, scale_aware]}
  run: [scale]
"""


def test_train_seed_writes_one_seed_s_policy_and_curve(tmp_path, smoke_graphs):
    work = copy_workflow(tmp_path / "wf")
    (work / "scale.yaml").write_text(SCALE)
    target = "results/train/task=go_to_position/variant=scale_aware/seed=1"
    proc = snakemake(work, f"{target}/policy.pt", f"{target}/curve.parquet", "--cores", "1",
                     "--configfile", "config/smoke.yaml", "scale.yaml")
    assert "train_seed" in proc.stdout + proc.stderr
    curve = pd.read_parquet(work / target / "curve.parquet")
    assert len(curve) == 16 and (curve.seed == 1).all() and (curve.variant == "scale_aware").all()
