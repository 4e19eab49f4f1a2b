"""Kill-and-resume of the smoke DAG on the local executor.

A Snakemake run killed with SIGKILL in the middle of a ``train`` job (what a
crashed node, an OOM kill or a pre-empted CI runner does) must leave nothing
that a rerun takes for a finished output, and the resumed run must produce
tables value-identical to an uninterrupted run.

The test works on a copy of the session's shared smoke run (``conftest.smoke_run``) in
a temporary directory, so it neither reads nor writes the repository's ``results/``
nor recomputes what the shared run already did: the copy loses one ``train`` job's
outputs (every seed of the first task's first main variant), its evaluation and
everything built from all jobs, so the killed run has that job and what depends on it
to do; the killed and the resumed run build the train and eval tables (not the
statistics and report, the shared run's to test), and the resumed run's tables are
compared with the shared run's. ``SWARMSCALE_E2E_TIMEOUT`` (seconds per Snakemake run,
default 1800) bounds each run; ``SWARMSCALE_E2E_KILL_AFTER`` (default 5 s) is how long
the train job runs before the kill. ``SWARMSCALE_E2E_REPO`` points the test at another
workflow (a stand-in DAG): it then starts from an empty copy of it.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from _smoke import forget_job

from conftest import ROOT, copy_run
from swarmscale.compare import tables_equal

pytestmark = pytest.mark.e2e

# The workflow under test; SWARMSCALE_E2E_REPO points elsewhere (a stand-in DAG).
REPO = Path(os.environ.get("SWARMSCALE_E2E_REPO", Path(__file__).resolve().parents[2]))
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
BASE_ARGS = ["--cores", "2", "--configfile", "config/smoke.yaml"]
TIMEOUT = float(os.environ.get("SWARMSCALE_E2E_TIMEOUT", "1800"))
# Seconds a train job runs before the kill: long enough to be inside the job,
# short enough to come before it ends.
KILL_AFTER = float(os.environ.get("SWARMSCALE_E2E_KILL_AFTER", "5.0"))
# Never copied: outputs, Snakemake state, environments and caches.
COPY_IGNORE = shutil.ignore_patterns(
    ".git", ".venv", "results", ".snakemake", "__pycache__", "*.egg-info",
    ".pytest_cache", ".ruff_cache", ".gl", "dist", "build",
)  # fmt: skip

# Snakemake prints "rule train:" (then "    jobid: N") when it starts a job and
# "Finished jobid: N (Rule: train)" when that job is done.
RULE_START = re.compile(r"^(?:local)?rule (?P<rule>\w+):\s*$")
JOBID = re.compile(r"^\s+jobid: (?P<jobid>\d+)\s*$")
WILDCARDS = re.compile(r"^\s+wildcards: (?P<wildcards>.+?)\s*$")
OUTPUT = re.compile(r"^\s+output: (?P<output>.+?)\s*$")
FINISHED = re.compile(r"Finished jobid: (?P<jobid>\d+)")


def _need_dag() -> None:
    missing = [p for p in ("Snakefile", "config/smoke.yaml") if not (REPO / p).is_file()]
    if missing:
        pytest.skip(f"workflow not in place yet: {missing}")


def _copy_workflow(dest: Path) -> Path:
    shutil.copytree(REPO, dest, ignore=COPY_IGNORE, symlinks=True)
    return dest


def _run(workdir: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*SNAKEMAKE, *extra, *BASE_ARGS],  # --configfile takes every argument after it
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        check=False,
    )


def _check_ok(proc: subprocess.CompletedProcess[str], what: str) -> None:
    tail = (proc.stdout + proc.stderr)[-6000:]
    assert proc.returncode == 0, f"{what} failed (exit {proc.returncode}); last output:\n{tail}"


def _started_jobs(log: str) -> dict[str, dict[str, str]]:
    """Parse Snakemake's job blocks: jobid -> {rule, wildcards, output}."""
    jobs: dict[str, dict[str, str]] = {}
    rule: str | None = None
    block: dict[str, str] = {}
    for line in log.splitlines():
        if m := RULE_START.match(line):
            rule, block = m["rule"], {"rule": m["rule"]}
        elif rule is None:
            continue
        elif m := OUTPUT.match(line):
            block["output"] = m["output"]
        elif m := WILDCARDS.match(line):
            block["wildcards"] = m["wildcards"]
        elif m := JOBID.match(line):
            jobs[m["jobid"]] = block
        elif not line.startswith(" "):
            rule = None
    return jobs


def _kill_tree(proc: subprocess.Popen[str]) -> None:
    """SIGKILL Snakemake, its process group and every descendant (a crash)."""
    try:
        victims = psutil.Process(proc.pid).children(recursive=True)
    except psutil.NoSuchProcess:
        victims = []
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    for child in victims:
        try:
            child.kill()
        except psutil.NoSuchProcess:
            pass
    proc.wait(timeout=60)
    psutil.wait_procs(victims, timeout=30)


def _kill_during_train(workdir: Path, *targets: str) -> tuple[dict[str, str], float, str]:
    """Start the smoke run (of ``targets``, default all), SIGKILL it while a train job runs.

    Returns:
        The killed train job's block (rule, wildcards, output), the kill time,
        and the run's output up to the kill.
    """
    log_path = workdir / "killed-run.log"
    with log_path.open("w") as log_file:
        proc = subprocess.Popen(
            [*SNAKEMAKE, *targets, *BASE_ARGS],
            cwd=workdir,
            stdout=log_file,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,  # own process group, like a shell job
        )
        try:
            deadline = time.monotonic() + TIMEOUT
            victim: dict[str, str] | None = None
            while time.monotonic() < deadline and proc.poll() is None:
                log = log_path.read_text()
                finished = set(FINISHED.findall(log))
                running = {
                    jobid: job
                    for jobid, job in _started_jobs(log).items()
                    if job["rule"] == "train" and jobid not in finished
                }
                if running:
                    jobid, victim = next(iter(running.items()))
                    time.sleep(KILL_AFTER)
                    if jobid not in set(FINISHED.findall(log_path.read_text())):
                        break
                    victim = None  # finished in the meantime: wait for the next one
                time.sleep(0.2)
            kill_time = time.time()
        finally:
            _kill_tree(proc)
    log = log_path.read_text()
    assert victim is not None, (
        "no train job was caught running before the run ended; lower "
        f"SWARMSCALE_E2E_KILL_AFTER or check the log:\n{log[-4000:]}"
    )
    return victim, kill_time, log


def _train_outputs(job: dict[str, str]) -> list[str]:
    return [p.strip() for p in job.get("output", "").split(",") if p.strip()]


# What the resumed copy of the shared run builds and compares: the tables of every train
# and evaluate job. The statistics, figures and report built from them are the shared
# run's to test; rebuilding them here would add a minute and check nothing new.
TABLES = ("results/tables/train.parquet", "results/tables/eval.parquet")


def test_kill_minus_nine_mid_train_then_resume_gives_identical_tables(
    tmp_path: Path, smoke_run: Path
) -> None:
    _need_dag()
    if REPO == ROOT:  # the shared run, less one train job and the tables built from it
        killed = copy_run(smoke_run, tmp_path / "killed")
        forgotten = f"results/train/{forget_job(killed)}"
        targets = TABLES
    else:  # a stand-in DAG: all of it
        killed, forgotten, targets = _copy_workflow(tmp_path / "killed"), None, ()

    # 1. Kill -9 the whole Snakemake process group while a train job runs.
    victim, kill_time, killed_log = _kill_during_train(killed, *targets)
    outputs = _train_outputs(victim)
    assert outputs, f"could not read the killed job's outputs from:\n{killed_log[-3000:]}"
    assert any(o.endswith("policy.pt") for o in outputs), outputs
    if forgotten is not None:
        assert all(o.startswith(forgotten) for o in outputs), (outputs, forgotten)
    assert not (killed / "results/tables/train.parquet").exists(), "DAG finished before the kill"

    # 2. Nothing the killed job left is taken for complete: without
    #    --rerun-incomplete Snakemake refuses its partial files, and a dry run
    #    schedules the killed job again.
    partial = [o for o in outputs if (killed / o).exists()]
    strict = _run(killed, "--dry-run", *targets)
    if partial:
        assert strict.returncode != 0, "partial outputs were accepted as complete"
        text = strict.stdout + strict.stderr
        assert "IncompleteFilesException" in text, text[-3000:]
        for path in partial:
            assert path in text, f"{path} not reported incomplete:\n{text[-3000:]}"
    plan = _run(killed, "--dry-run", "--rerun-incomplete", *targets)
    _check_ok(plan, "dry run after the kill")
    planned = _started_jobs(plan.stdout + plan.stderr)
    assert any(
        j["rule"] == "train" and j.get("wildcards") == victim.get("wildcards")
        for j in planned.values()
    ), f"killed job {victim} is not rescheduled:\n{plan.stdout[-3000:]}"

    # 3. Resume with the same command. SIGKILL leaves Snakemake's directory
    #    lock behind, so the documented recovery is --unlock, then the rerun.
    _check_ok(_run(killed, "--unlock"), "snakemake --unlock")
    resumed = _run(killed, "--rerun-incomplete", *targets)
    _check_ok(resumed, "resumed run")
    for path in outputs:
        target = killed / path
        assert target.exists(), f"{path} missing after the resume"
        assert target.stat().st_mtime >= kill_time, f"{path} was not rewritten by the resume"
    incomplete_dir = killed / ".snakemake" / "incomplete"
    if incomplete_dir.is_dir():
        left = [p for p in incomplete_dir.rglob("*") if p.is_file()]
        assert not left, f"incomplete markers left after the resume: {left}"
    done = _run(killed, "--dry-run", *targets)
    _check_ok(done, "dry run after the resume")
    assert "Nothing to be done" in done.stdout + done.stderr, done.stdout[-3000:]

    # 4. Same values as the run that was never interrupted: the session's shared smoke run.
    assert tables_equal(smoke_run, killed, tables=("train", "eval")) == []
