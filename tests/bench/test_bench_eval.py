"""bench eval: the reference job of 31661be writes today's files; the report prints the ratio."""

import pandas as pd
import pytest

from swarmscale.bench import eval as bench_eval
from swarmscale.config import validate_config


@pytest.fixture(scope="module")
def study(paper_config):
    cfg = paper_config()
    cfg["env"]["max_steps"] = 4
    cfg["evaluate"].update(episodes=3, record_episodes=2)
    cfg["study"].update(seeds=[0, 1, 2], tasks=["obstacle_avoidance"])
    return validate_config(cfg)


def all_checkpoints(study, root):
    return {v: bench_eval.checkpoints(study, "obstacle_avoidance", v, root, None)
            for v in ("dgql", "random", "greedy")}


def test_reference_jobs_and_the_new_job_write_the_same_files(study, tmp_path):
    ckpts = all_checkpoints(study, tmp_path)
    assert list(ckpts["dgql"]) == [0, 1, 2] and all(ckpts["dgql"].values())
    assert set(ckpts["greedy"].values()) == {None}
    parts = {side: bench_eval.time_job(side, study, "obstacle_avoidance", 5, ckpts,
                                       tmp_path / side) for side in bench_eval.SIDES}
    for p in parts.values():
        assert p["cpu"] > 0 and p["wall"] > 0
        assert {"rollout", "act", "vmas", "metrics", "parquet", "mcap"} <= set(p)
        assert p["act"] + p["vmas"] <= p["rollout"] <= p["wall"]
    same = bench_eval.compare_outputs(tmp_path / "reference", tmp_path / "new", ckpts, 5)
    assert same == {"files": 27, "identical": 27, "episode_rows": 27, "different_rows": 0}


def test_compare_outputs_counts_a_changed_file(study, tmp_path):
    ckpts = {"greedy": bench_eval.checkpoints(study, "obstacle_avoidance", "greedy", tmp_path,
                                              None)}
    for side in bench_eval.SIDES:
        bench_eval.time_job(side, study, "obstacle_avoidance", 3, ckpts, tmp_path / side)
    path = bench_eval.job_outputs(tmp_path / "new", ckpts, 3)[("greedy", 1, 3)][0]
    df = pd.read_parquet(path)
    df.loc[0, "terminal_distance"] += 1.0
    df.to_parquet(path)
    same = bench_eval.compare_outputs(tmp_path / "reference", tmp_path / "new", ckpts, 3)
    assert (same["identical"], same["different_rows"]) == (8, 1)


def test_checkpoints_from_a_results_tree_are_named_when_missing(study, tmp_path):
    with pytest.raises(FileNotFoundError, match=r"seed=0/policy\.pt"):
        bench_eval.checkpoints(study, "obstacle_avoidance", "dgql", tmp_path, tmp_path)


@pytest.mark.slow
def test_run_and_report_print_the_ratio(study, tmp_path, capsys):
    res = bench_eval.run(study, [], [3, 5], rounds=1, policies=None, rss=lambda *a: 321.0)
    assert {(r["side"], r["n"]) for r in res["rows"]} == {
        (s, n) for s in bench_eval.SIDES for n in (3, 5)}
    summary = bench_eval.report(study, res, [3, 5], cores=2, efficiency=0.75,
                                fixed={"cpu": 1.0, "wall": 1.0})
    out = capsys.readouterr().out
    assert "faster per CPU second" in out and "than the jobs of 31661be" in out
    assert "per env step" in out and "321 MB" in out
    assert summary["identical_files"] == summary["files"] == 2 * 3 * 3 * 3
    assert summary["different_rows"] == 0
    # values, not speed: the ratio and the projection are whatever this machine measured
    assert summary["ratio_cpu"] > 0 and set(summary["projected_cpu"]) == set(bench_eval.SIDES)


@pytest.mark.slow  # a fresh interpreter importing torch, VMAS and PyG: seconds to tens
def test_peak_rss_of_a_job_in_a_fresh_interpreter(paper_config, tmp_path):
    import yaml

    cfg = paper_config()
    cfg["env"]["max_steps"] = 2
    cfg["evaluate"].update(episodes=2, record_episodes=1)
    cfg["study"].update(seeds=[0, 1])
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    study = validate_config(cfg)
    ckpts = {v: bench_eval.checkpoints(study, "go_to_position", v, tmp_path, None)
             for v in ("dgql", "greedy")}
    mb = bench_eval.peak_rss_of_job([str(path)], "go_to_position", 4, ckpts, tmp_path / "job")
    assert 100 < mb < 4000  # torch, VMAS and PyG alone take a few hundred MB
    assert (tmp_path / "job" / "variant=greedy" / "seed=1" / "n=4" / "trajectories.mcap").is_file()
