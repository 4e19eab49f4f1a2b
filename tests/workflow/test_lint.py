import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_ruff_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    out = subprocess.run([ruff, "check", "."], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_lock_pins_everything_exactly_and_no_cuda():
    lines = [
        ln.strip() for ln in (ROOT / "environment.lock").read_text().splitlines()
        if ln.strip() and not ln.startswith("#")
    ]
    assert all("==" in ln for ln in lines), [ln for ln in lines if "==" not in ln]
    names = {ln.split("==")[0].lower() for ln in lines}
    for needed in ("snakemake", "torch", "torch-geometric", "vmas", "pandas", "pyarrow",
                   "seaborn", "scipy", "statsmodels", "mcap", "pytest", "pytest-xdist",
                   "snakemake-executor-plugin-slurm"):
        assert needed in names, needed
    assert "torch==2.13.0+cpu" in lines
    assert not [n for n in names if n.startswith("nvidia-") or n == "triton"]


def test_ci_runs_the_readme_test_command():
    """.ci/run runs the README's test command as a command of its own (in the background
    beside the Slurm check: ``make test &``), not some variant of it."""
    ci = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    readme = (ROOT / "README.md").read_text()
    assert "make test " in readme  # the Tests section's command
    assert [ln for ln in ci if ln in ("make test", "make test &")] == ["make test &"]
