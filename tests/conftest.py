"""Shared fixtures: the paper config; the whole smoke DAG, run once per test session.

The expensive things of the suite are built once per session and shared:

- ``smoke_run``: a workflow copy on which the whole smoke DAG
  (``config/smoke.yaml``) and its report have run. A test that only *reads* its
  outputs takes the fixture; a test that must *change* a run (kill and resume,
  a corrupted file) takes it too and works on ``copy_run(smoke_run, tmp_path /
  "run")``, never on the shared directory itself.
- ``smoke_graphs``: for a test that compiles the smoke run's graphs (same model,
  same shapes): it waits for the session's smoke run, if the session builds one,
  so inductor loads them from its on-disk cache instead of compiling them again.
- ``paper_config``: ``config/config.yaml`` read once.

The smoke run is built in the background (``tests/_smoke.py``): as soon as
collection shows that a selected test uses ``smoke_run``, the DAG starts beside
the tests, and the fixture waits for it only when a test that needs it comes up.
It lives in a directory that every xdist worker of the session sees (the parent
of the workers' basetemps), behind a file lock, so that it is built once per
session whatever the number of workers, and once when run serially (``-p
no:xdist`` or ``-n 0``). Under xdist (``make test`` runs ``-n 2``) the tests are
ordered so that the long ones start first (``e2e``, then ``slow``, then the rest)
and the users of the smoke run come last, when it is ready.

``SWARMSCALE_SMOKE_DIR`` puts the shared run into that directory instead
(``.ci/run`` does, and hands it to the Slurm check as its local reference). It
must be empty or hold a smoke run of an earlier session (which is replaced: each
session builds its own).
"""

from __future__ import annotations

import copy
import os
import re
import shutil
import signal
import subprocess
import sys
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

import _smoke
import pytest
from _smoke import COPY_IGNORE, ROOT, SMOKE, TIMEOUT, copy_workflow

__all__ = ["COPY_IGNORE", "ROOT", "SMOKE", "TIMEOUT", "copy_run", "copy_workflow", "planned_jobs",
           "snakemake"]

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
# Every snakemake the suite starts (and the background smoke build) finds the stand-in
# scontrol of tests/no_slurm_controller first: it spares the Slurm plugin's ~9 s probe of
# a controller that the local tests never use (see the script).
NO_SLURM_CONTROLLER = Path(__file__).parent / "no_slurm_controller"
os.environ["PATH"] = f"{NO_SLURM_CONTROLLER}{os.pathsep}{os.environ.get('PATH', '')}"
#: The fixture whose users wait for the shared smoke run.
SMOKE_FIXTURE = "smoke_run"
#: The fixture whose users compile the smoke run's graphs: after it, if the session builds it.
GRAPHS_FIXTURE = "smoke_graphs"
# One id per test session, the same in every xdist worker of it.
SESSION = os.environ.get("PYTEST_XDIST_TESTRUNUID") or uuid.uuid4().hex
# The build this process started, if it did (it waits for it before it exits).
_builder: subprocess.Popen | None = None


def copy_run(run: Path, dest: Path) -> Path:
    """A copy of a finished workflow run (results and Snakemake state included) at ``dest``.

    File times are kept, so Snakemake finds the copy as complete as the original;
    a test then deletes or changes what it needs rerun.
    """
    shutil.copytree(run, dest, symlinks=True)
    return dest


def snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run snakemake in ``workdir``; on failure show the tail of its output."""
    proc = subprocess.run(
        [*SNAKEMAKE, *args], cwd=workdir, capture_output=True, text=True, timeout=TIMEOUT,
    )
    if check and proc.returncode != 0:
        pytest.fail(f"snakemake {' '.join(args)} failed:\n{(proc.stdout + proc.stderr)[-6000:]}")
    return proc


def planned_jobs(proc: subprocess.CompletedProcess) -> dict[str, int]:
    """Job counts per rule from the table a Snakemake dry run prints."""
    counts = {}
    for line in (proc.stdout + proc.stderr).splitlines():
        m = re.match(r"^(\w+)\s+(\d+)$", line.strip())
        if m and m.group(1) not in ("total", "job"):
            counts[m.group(1)] = int(m.group(2))
    return counts


def _shared_dir(config: pytest.Config) -> Path:
    """Where the session's smoke run lives: seen by every xdist worker of the session."""
    chosen = os.environ.get("SWARMSCALE_SMOKE_DIR")
    if chosen:
        return Path(chosen).resolve()
    base = config._tmp_path_factory.getbasetemp()  # what the tmp_path_factory fixture uses
    # xdist workers get <basetemp>/popen-gwN; the parent is the session's own
    session = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    return session / "smoke_run"


def _start_smoke_run(config: pytest.Config) -> None:
    global _builder
    started = _smoke.start(_shared_dir(config), SESSION)
    _builder = started or _builder


def _uses_smoke_run(item: pytest.Item) -> bool:
    return SMOKE_FIXTURE in getattr(item, "fixturenames", ())


def _waits_for_smoke_run(item: pytest.Item) -> bool:
    return _uses_smoke_run(item) or GRAPHS_FIXTURE in getattr(item, "fixturenames", ())


@pytest.hookimpl(trylast=True)  # after -m/-k deselection: only what will run counts
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Start the smoke run if a selected test needs it; under xdist, long tests first."""
    if os.environ.get("PYTEST_XDIST_WORKER"):

        def rank(item: pytest.Item) -> int:
            if _waits_for_smoke_run(item):
                return 3  # last: by then the background build is done
            if item.get_closest_marker("e2e"):
                return 0
            return 1 if item.get_closest_marker("slow") else 2

        items.sort(key=rank)  # stable: the file order within each rank
    planning = config.option.collectonly or config.option.setupplan
    if not planning and any(_uses_smoke_run(item) for item in items):
        try:
            _start_smoke_run(config)
        except _smoke.SmokeRunError as err:
            raise pytest.UsageError(str(err)) from None


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Wait for a build this process started (other workers may need it); stop it if aborted."""
    if _builder is None or _builder.poll() is not None:
        return
    if exitstatus == pytest.ExitCode.INTERRUPTED:
        os.killpg(_builder.pid, signal.SIGTERM)
    _builder.wait()


@pytest.fixture(scope="session")
def smoke_run(pytestconfig: pytest.Config) -> Path:
    """A workflow copy on which the whole smoke DAG and its report have run (read only).

    Started in the background at collection; this waits for it. A failed build
    fails every test that asks for it with the same message.
    """
    shared = _shared_dir(pytestconfig)
    state = _smoke.read_state(shared)
    if state is None or state["session"] != SESSION:  # asked for without being collected
        _start_smoke_run(pytestconfig)
    try:
        return _smoke.wait(shared, SESSION)
    except _smoke.SmokeRunError as err:
        pytest.fail(str(err))


@pytest.fixture(scope="session")
def smoke_graphs(pytestconfig: pytest.Config) -> None:
    """Wait for the session's smoke run, if it builds one, so its compiled graphs are on disk.

    For a test that compiles a learning step or forward of the same shapes and
    model as the smoke run's (inductor's FX graph cache then loads them instead
    of compiling them again). Unlike ``smoke_run`` it starts no build: alone, or
    in a session without smoke-run users, the test compiles its own graphs. A
    failed build only costs the test its cache hits.
    """
    shared = _shared_dir(pytestconfig)
    state = _smoke.read_state(shared)
    if state is not None and state["session"] == SESSION:
        try:
            _smoke.wait(shared, SESSION)
        except _smoke.SmokeRunError:
            pass  # the users of smoke_run report it


@pytest.fixture(scope="session")
def paper_config() -> Callable[[], dict[str, Any]]:
    """A factory of fresh copies of the repository's ``config/config.yaml``, as a dict.

    Read once per session, relative to the repository (not the cwd); each call
    returns a deep copy that a test may change before ``validate_config``.
    """
    from swarmscale.config import load_config

    raw = load_config([ROOT / "config" / "config.yaml"])
    return lambda: copy.deepcopy(raw)


@pytest.fixture(autouse=True)
def one_torch_thread():
    """Every test runs torch on one intra-op thread, as every job of the DAG does.

    The jobs' rules declare ``threads: 1`` and the entry points set torch to
    it. The bitwise claims the tests make (seeds stacked in one learner equal
    each seed alone, reruns equal) hold at that setting; with two threads a
    reduction over a stacked seed axis can split differently and differ in
    the last bit. Pinning it here also keeps a test's outcome independent of
    which earlier test last called ``torch.set_num_threads``.
    """
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
