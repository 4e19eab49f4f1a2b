"""The shared smoke run's helpers: what ``.ci/run`` waits on before the Slurm check, and
the cut that the kill-and-resume test and the quick Slurm check resume from."""

import os
import shutil
import subprocess
import sys

import _smoke
import pytest


def _await(shared, pid):
    return subprocess.run([sys.executable, _smoke.__file__, "--await", str(shared), str(pid)],
                          capture_output=True, text=True, timeout=60)


def test_await_returns_once_the_run_is_built(tmp_path):
    _smoke._write_state(tmp_path, session="s", status="ok", pid=os.getpid(), error="")
    assert _smoke.await_built(tmp_path, os.getpid(), poll=0.01) == 0
    assert _await(tmp_path, os.getpid()).returncode == 0


def test_await_fails_with_the_builds_error(tmp_path):
    _smoke._write_state(tmp_path, session="s", status="failed", pid=os.getpid(),
                        error="snakemake failed: rule train")
    proc = _await(tmp_path, os.getpid())
    assert proc.returncode == 1 and "rule train" in proc.stderr


def test_await_fails_when_the_test_session_ends_without_a_run(tmp_path):
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    proc = _await(tmp_path, gone.pid)  # no state file at all, and the session is gone
    assert proc.returncode == 1 and f"pid {gone.pid}" in proc.stderr
    _smoke._write_state(tmp_path, session="s", status="building", pid=os.getpid(), error="")
    assert _smoke.await_built(tmp_path, gone.pid, poll=0.01) == 1  # still building: no run


def _finished_run(root):
    """A stand-in for a finished smoke run: its configs and a results tree of two jobs."""
    shutil.copytree(_smoke.ROOT / "config", root / "config")
    res = root / "results"
    for stage in ("train", "eval"):
        for job in ("task=go_to_position/variant=dgql", "task=obstacle_avoidance/variant=k3"):
            (res / stage / job / "seed=0").mkdir(parents=True)
            (res / stage / job / "seed=0" / "x.parquet").write_text("x")
    for kept in ("bench", "logs", "benchmarks"):
        (res / kept).mkdir()
    (res / "tables").mkdir()
    (res / "tables" / "train.parquet").write_text("x")
    (res / "MANIFEST.tsv").write_text("x")
    return root


def test_forget_job_drops_the_first_main_job_and_every_aggregate(tmp_path):
    run = _finished_run(tmp_path / "run")
    assert _smoke.forget_job(run) == "task=go_to_position/variant=dgql"  # smoke: tasks[0], dgql
    res = run / "results"
    for stage in ("train", "eval"):
        assert not (res / stage / "task=go_to_position/variant=dgql").exists()
        assert (res / stage / "task=obstacle_avoidance/variant=k3/seed=0/x.parquet").exists()
    assert sorted(p.name for p in res.iterdir()) == ["bench", "benchmarks", "eval", "logs",
                                                     "train"]
    with pytest.raises(FileNotFoundError, match="results/train/task=go_to_position"):
        _smoke.forget_job(run)  # already forgotten: named, not passed over


def test_forget_from_the_command_line_prints_the_job(tmp_path):
    run = _finished_run(tmp_path / "run")
    proc = subprocess.run([sys.executable, _smoke.__file__, "--forget", str(run),
                           "config/smoke.yaml"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "task=go_to_position/variant=dgql"
    assert not (run / "results/eval/task=go_to_position/variant=dgql").exists()
