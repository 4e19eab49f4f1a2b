"""Shared fixtures: the paper config; the whole smoke DAG, run once per session."""

from __future__ import annotations

import copy
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
SMOKE = ["--cores", "2", "--configfile", "config/smoke.yaml"]
COPY_IGNORE = shutil.ignore_patterns(
    ".git", ".venv", "results", ".snakemake", "__pycache__", "*.egg-info",
    ".pytest_cache", ".ruff_cache", ".gl", "dist", "build",
)
TIMEOUT = float(os.environ.get("SWARMSCALE_E2E_TIMEOUT", "1800"))


def copy_workflow(dest: Path) -> Path:
    """A copy of the repository's workflow (no results, no state) at ``dest``."""
    shutil.copytree(ROOT, dest, ignore=COPY_IGNORE, symlinks=True)
    return dest


def snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run snakemake in ``workdir``; on failure show the tail of its output."""
    proc = subprocess.run(
        [*SNAKEMAKE, *args], cwd=workdir, capture_output=True, text=True, timeout=TIMEOUT,
    )
    if check and proc.returncode != 0:
        pytest.fail(f"snakemake {' '.join(args)} failed:\n{(proc.stdout + proc.stderr)[-6000:]}")
    return proc


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory) -> Path:
    """A workflow copy on which the whole smoke DAG and its report have run."""
    work = copy_workflow(tmp_path_factory.mktemp("smoke") / "wf")
    snakemake(work, *SMOKE)
    snakemake(work, *SMOKE, "--report", "results/report.html")
    return work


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
