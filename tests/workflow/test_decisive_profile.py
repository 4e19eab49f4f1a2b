"""The decisive profile: planned at full size, and run end to end at smoke size through the
claims (three main variants at the same seeds, their ablation group, the nested study, short
MCAP files), on Go-to-Position only (config/decisive_smoke.yaml)."""

from __future__ import annotations

import pandas as pd
import pytest

from conftest import copy_workflow, planned_jobs, snakemake

pytestmark = pytest.mark.e2e

PROFILE = ["--configfile", "config/decisive.yaml"]
SMOKE = ["--configfile", "config/decisive.yaml", "config/smoke.yaml", "config/decisive_smoke.yaml"]
RESULTS = "results/decisive_smoke"


@pytest.fixture(scope="module")
def wf(tmp_path_factory):
    return copy_workflow(tmp_path_factory.mktemp("decisive") / "wf")


def test_the_profile_plans_three_variants_at_twelve_seeds(wf):
    proc = snakemake(wf, "-n", "--cores", "2", *PROFILE)
    counts = planned_jobs(proc)
    assert counts["train"] == 2 * 3  # (task, variant) jobs of 12 seeds each
    assert counts["evaluate_main"] == 2  # every variant, seed and baseline of a task in one
    assert counts["ablation_group"] == 1 and counts["stats_claims"] == 1
    assert "train_ablation" not in counts  # the group's variants are the main ones
    text = proc.stdout + proc.stderr
    assert "variant=sum/seed=11/policy.pt" in text and "variant=mlp/seed=11/policy.pt" in text
    assert "seed=12" not in text


def test_smoke_sized_profile_runs_through_the_claims(wf):
    targets = [f"{RESULTS}/stats/claims.parquet", f"{RESULTS}/stats/ablation/group=decisive/"
               "comparisons.parquet"]
    snakemake(wf, *targets, "--cores", "2", *SMOKE)
    res = wf / RESULTS
    ev = pd.read_parquet(res / "tables/eval.parquet")
    assert set(ev.variant) == {"dgql", "mlp", "sum", "random", "greedy"}
    assert ev.groupby("variant").seed.nunique().to_dict() == {
        "dgql": 2, "mlp": 2, "sum": 2, "random": 2, "greedy": 2}
    claims = pd.read_parquet(res / "stats/claims.parquet")
    rows = claims[claims.role == "claim"]
    assert rows.verdict_nested.notna().all()  # the nested study's verdict on every claim row
    assert claims[claims.role != "claim"].verdict_nested.isna().all()
    h2 = rows[(rows.claim_id == "h2_dgql_vs_mlp") & (rows.task == "go_to_position")]
    assert len(h2) == 1
    assert (h2.verdict != "not tested").all() and (h2.n_units_reference == 2).all()
    comp = pd.read_parquet(res / "stats/ablation/group=decisive/comparisons.parquet")
    assert set(comp.variant) == {"mlp", "sum"}
    from swarmscale.evaluation.trajectories import read_metadata

    meta = read_metadata(res / "eval/task=go_to_position/variant=sum/seed=1/n=15/"
                         "trajectories.mcap")
    assert meta["episodes"] == 2  # evaluate.mcap_episodes
