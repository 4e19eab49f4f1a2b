"""The session's shared smoke run: built once, in the background, by whichever process asks first.

``tests/conftest.py`` starts :func:`start` as soon as collection shows that a selected
test uses the ``smoke_run`` fixture; the build (``python tests/_smoke.py``) then runs
beside the unit tests, and the fixture waits in :func:`wait` for its state file. The
first process of the session to take the directory's lock builds; every other one
(another xdist worker) finds the state file of its session and only waits. The
state file says which session built the run, its builder's pid and how it went.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
SMOKE = ["--cores", "2", "--configfile", "config/smoke.yaml"]
COPY_IGNORE = shutil.ignore_patterns(
    ".git", ".venv", "results", ".snakemake", "__pycache__", "*.egg-info",
    ".pytest_cache", ".ruff_cache", ".gl", "dist", "build",
)
TIMEOUT = float(os.environ.get("SWARMSCALE_E2E_TIMEOUT", "1800"))
STATE, LOCK, LOG = "smoke-run.json", "smoke-run.lock", "smoke-run.log"


class SmokeRunError(RuntimeError):
    """The shared smoke run could not be built (the message has the output's tail)."""


def copy_workflow(dest: Path) -> Path:
    """A copy of the repository's workflow (no results, no state) at ``dest``."""
    shutil.copytree(ROOT, dest, ignore=COPY_IGNORE, symlinks=True)
    return dest


def read_state(shared: Path) -> dict | None:
    """The state file of ``shared``, or None when there is none."""
    path = shared / STATE
    return json.loads(path.read_text()) if path.exists() else None


def _write_state(shared: Path, **state) -> None:
    tmp = shared / f"{STATE}.tmp"
    tmp.write_text(json.dumps(state))
    tmp.replace(shared / STATE)


def _claim(shared: Path, state: dict | None) -> None:
    """Clear what an earlier session left in ``shared``; refuse what is not a smoke run."""
    if state is None and any(p.name not in (LOCK, LOG) for p in shared.iterdir()):
        raise SmokeRunError(f"{shared} is neither empty nor a smoke run of an earlier test "
                            f"session (no {STATE}); left alone")
    if (shared / "wf").exists():
        shutil.rmtree(shared / "wf")


def start(shared: Path, session: str) -> subprocess.Popen | None:
    """Start the session's build in ``shared`` unless a process of the session already has.

    Returns:
        The builder process when this call started it, else None.
    """
    from filelock import FileLock

    shared.mkdir(parents=True, exist_ok=True)
    with FileLock(shared / LOCK):
        state = read_state(shared)
        if state is not None and state["session"] == session:
            return None
        _claim(shared, state)
        with (shared / LOG).open("w") as log:
            proc = subprocess.Popen([sys.executable, __file__, str(shared), session],
                                    stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)
        _write_state(shared, session=session, status="building", pid=proc.pid, error="")
    return proc


def wait(shared: Path, session: str, poll: float = 0.5) -> Path:
    """Wait for the session's build in ``shared``; its workflow directory.

    Raises:
        SmokeRunError: The build failed, its builder died, or it took longer than
            twice ``SWARMSCALE_E2E_TIMEOUT``.
    """
    import psutil

    deadline = time.monotonic() + 2 * TIMEOUT
    while time.monotonic() < deadline:
        state = read_state(shared)
        if state is None or state["session"] != session:
            raise SmokeRunError(f"no smoke run of this session was started in {shared}")
        if state["status"] == "ok":
            return shared / "wf"
        if state["status"] == "failed":
            raise SmokeRunError(f"the session's smoke run failed:\n{state['error']}")
        if not psutil.pid_exists(state["pid"]):
            time.sleep(poll)  # it may have written its state just now
            if read_state(shared)["status"] == "building":
                raise SmokeRunError(f"the smoke run's builder (pid {state['pid']}) died; "
                                    f"log: {shared / LOG}")
        time.sleep(poll)
    raise SmokeRunError(f"the smoke run took more than {2 * TIMEOUT:.0f} s; log: {shared / LOG}")


def _snakemake(work: Path, *args: str) -> None:
    proc = subprocess.run([*SNAKEMAKE, *args], cwd=work, capture_output=True, text=True,
                          timeout=TIMEOUT)
    print(proc.stdout + proc.stderr, flush=True)
    if proc.returncode != 0:
        raise SmokeRunError(f"snakemake {' '.join(args)} failed:\n"
                            f"{(proc.stdout + proc.stderr)[-6000:]}")


def build(shared: Path, session: str) -> None:
    """Copy the workflow to ``shared/wf``, run the smoke DAG and its report; write the state."""
    work = shared / "wf"
    try:
        copy_workflow(work)
        _snakemake(work, *SMOKE)
        _snakemake(work, *SMOKE, "--report", "results/report.html")
    except Exception as err:
        _write_state(shared, session=session, status="failed", pid=os.getpid(),
                     error=f"{type(err).__name__}: {err}"[-6000:])
        raise
    _write_state(shared, session=session, status="ok", pid=os.getpid(), error="")


# What the train and evaluate jobs of one (task, variant) write; every other entry of
# results/ is built from all of them (tables, statistics, figures, manifest, archive).
PER_JOB = ("train", "eval", "bench", "logs", "benchmarks")


def forget_job(run: Path, configfile: str = "config/smoke.yaml") -> str:
    """Make the copy of a finished run at ``run`` one that has not yet run one of its jobs.

    The job is the first task's first main variant: its training of every seed and its
    evaluation go, and so does everything built from all jobs. Deleting the training
    alone would not do: Snakemake does not rerun a job whose consumers are all present.
    The kill-and-resume test and the quick Slurm check (``--forget``) resume from here.

    Returns:
        The job, ``task=<task>/variant=<variant>``.

    Raises:
        FileNotFoundError: The run has no training or evaluation of that job.
    """
    from swarmscale.config import load_config, validate_config

    study = validate_config(load_config([run / "config/config.yaml", run / configfile]))
    job = f"task={study.tasks[0]}/variant={study.variants[0]}"
    for stage in ("train", "eval"):  # its evaluation, so that its task's evaluation reruns
        folder = run / "results" / stage / job
        if not folder.is_dir():
            raise FileNotFoundError(f"the run {run} has no results/{stage}/{job}")
        shutil.rmtree(folder)
    for entry in (run / "results").iterdir():
        if entry.name not in PER_JOB:
            shutil.rmtree(entry) if entry.is_dir() else entry.unlink()
    return job


def await_built(shared: Path, watched: int, poll: float = 1.0) -> int:
    """Wait until the smoke run in ``shared`` is built, whatever session builds it.

    For ``.ci/run``, which starts the Slurm check as soon as the test session's
    smoke run (its local reference) exists, beside the rest of the tests.

    Args:
        shared: The directory of ``SWARMSCALE_SMOKE_DIR``.
        watched: The pid of the test session: if it ends before the run is
            built, there will be none.

    Returns:
        0 once the run is built; 1 if it failed, or the session ended without it.
    """
    import psutil

    while True:
        state = read_state(shared)
        if state is not None and state["status"] == "ok":
            return 0
        if state is not None and state["status"] == "failed":
            print(f"the smoke run in {shared} failed:\n{state['error']}", file=sys.stderr)
            return 1
        if not psutil.pid_exists(watched):
            print(f"the test session (pid {watched}) ended without a smoke run in {shared}",
                  file=sys.stderr)
            return 1
        time.sleep(poll)


if __name__ == "__main__":
    if sys.argv[1] == "--await":  # python tests/_smoke.py --await DIR PID
        sys.exit(await_built(Path(sys.argv[2]), int(sys.argv[3])))
    if sys.argv[1] == "--forget":  # python tests/_smoke.py --forget RUN CONFIGFILE
        print(forget_job(Path(sys.argv[2]), sys.argv[3]))
        sys.exit(0)
    build(Path(sys.argv[1]), sys.argv[2])
