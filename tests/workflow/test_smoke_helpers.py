"""The shared smoke run's waiting side: what ``.ci/run`` waits on before the Slurm check."""

import os
import subprocess
import sys

import _smoke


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
