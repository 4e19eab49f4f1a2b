"""The published-policies profile end to end: planned from a directory of files in the authors'
layout, a missing file named at parse time, and a smoke-sized run through the claims."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from _authors import write_authors_dir

from conftest import copy_workflow, planned_jobs, snakemake

pytestmark = pytest.mark.e2e

PROFILE = ["--configfile", "config/published_policies.yaml"]
SMOKE = ["--configfile", "config/published_policies.yaml", "config/published_smoke.yaml"]
RESULTS = "results/published_policies"


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    root = tmp_path_factory.mktemp("published")
    write_authors_dir(root / "models", seeds=range(10))
    return copy_workflow(root / "wf"), root / "models"


def _imports(models):
    return ["--config", f"imports={{dir: {models}}}"]  # last: --config takes what follows


def test_the_profile_plans_imports_instead_of_training(work):
    wf, models = work
    counts = planned_jobs(snakemake(wf, "-n", "--cores", "2", *PROFILE, *_imports(models)))
    assert counts["import_policy"] == 2  # one job per task, all 10 seeds
    assert not {"train", "train_ablation", "train_seed"} & set(counts)
    assert counts["evaluate_main"] == 2  # one job per task: dgql, random and greedy
    assert counts["aggregate_train"] == 1 and counts["stats_claims"] == 1


def test_a_missing_file_is_named_before_any_job(work, tmp_path):
    wf, models = work
    partial = tmp_path / "partial"
    partial.mkdir()
    for f in models.iterdir():
        if f.name != "experiment_ObstacleAvoidance-seed_7.pth":
            (partial / f.name).symlink_to(f)
    proc = snakemake(wf, "-n", "--cores", "2", *PROFILE, *_imports(partial), check=False)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "1 policy file(s) missing" in text and "experiment_ObstacleAvoidance-seed_7.pth" in text
    assert "jobid" not in text
    proc = snakemake(wf, "-n", "--cores", "2", *PROFILE, check=False)  # no directory named
    assert proc.returncode != 0 and "imports.dir: required" in proc.stdout + proc.stderr


def test_smoke_run_through_the_claims(work):
    """Import, evaluation with the authors' starts and tie order, tables, claims, Fig. 4."""
    wf, models = work
    targets = [f"{RESULTS}/stats/claims.parquet", f"{RESULTS}/figures/fig4_training.png"]
    snakemake(wf, *targets, "--cores", "2", *SMOKE, *_imports(models))
    res = wf / RESULTS
    assert not (res / "train/task=obstacle_avoidance/variant=dgql/seed=0/curve.parquet").exists()
    from swarmscale.policy.checkpoint import read_checkpoint
    from swarmscale.tables import read_metadata, sha256_file

    src = models / "experiment_ObstacleAvoidance-seed_1.pth"
    ckpt = read_checkpoint(res / "train/task=obstacle_avoidance/variant=dgql/seed=1/policy.pt")
    assert ckpt["extra"]["imported"]["sha256"] == sha256_file(src)
    job = res / "eval/task=obstacle_avoidance/variant=dgql/seed=1/n=12/episodes.parquet"
    assert json.loads(read_metadata(job)["swarmscale.policy_imported"])["file"] == str(src)
    ev = pd.read_parquet(res / "tables/eval.parquet")
    assert set(ev.variant) == {"dgql", "greedy"} and set(ev.n_agents) == {5, 12, 15}
    assert set(ev.task) == {"obstacle_avoidance"}
    assert ev.episode_seed.isna().all()
    from swarmscale.starts import authors_test_starts

    for task, g in ev.groupby("task"):
        want = [tuple(float(f"{v:.9g}") for v in c) for c in authors_test_starts()[task][:2]]
        got = sorted({(float(f"{x:.9g}"), float(f"{y:.9g}"))
                      for x, y in zip(g.start_x, g.start_y, strict=True)})
        assert got == sorted(want)
    assert len(pd.read_parquet(res / "tables/train.parquet")) == 0
    claims = pd.read_parquet(res / "stats/claims.parquet")
    training = claims[claims.claim_id.str.startswith("e")]
    assert len(training) and (training.verdict == "not tested").all()
    assert training.detail.str.contains("table 'train' is missing or empty").all()
    assert (claims[claims.role == "claim"].verdict != "not tested").any()  # the rest ran
    assert (res / "figures/fig4_training.png").stat().st_size > 1000
