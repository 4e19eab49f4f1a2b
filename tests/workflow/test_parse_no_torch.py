"""Parsing the DAG does not import torch: common.smk's parse-time imports stay light.

The test runs, in a fresh interpreter, every ``swarmscale`` import line of the
Snakefile and the rule files plus what common.smk does at parse time (schema and
dataclass validation of each study config, the compiler check), then asserts
that torch was never imported. A new torch-importing line in any .smk fails it.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WORKFLOW_FILES = [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]
IMPORT = re.compile(r"^\s*(from swarmscale[\w.]* import .+|import swarmscale[\w.]*.*)$")


def parse_time_imports() -> list[str]:
    """Every ``swarmscale`` import statement of the workflow files, stripped."""
    lines = []
    for path in WORKFLOW_FILES:
        for line in path.read_text().splitlines():
            m = IMPORT.match(line.split("#")[0].rstrip())
            if m:
                lines.append(m.group(1).strip())
    return lines


def test_the_scan_finds_the_imports():
    lines = parse_time_imports()
    assert any("swarmscale.config" in ln for ln in lines), lines


@pytest.mark.slow
@pytest.mark.parametrize("extra", [[], ["config/smoke.yaml"], ["config/authors_protocol.yaml"],
                                   ["config/published_policies.yaml"]])
def test_dag_parse_imports_no_torch(extra):
    configs = ["config/config.yaml", *extra]
    code = "\n".join([
        "import sys",
        "from snakemake.utils import validate",
        *parse_time_imports(),
        "from swarmscale.config import load_config, schema_path, validate_config",
        "from swarmscale.toolchain import check_compiler",
        f"cfg = load_config({json.dumps(configs)})",
        "validate(cfg, str(schema_path()))",
        "study = validate_config(cfg)",
        "try:\n    check_compiler()\nexcept RuntimeError:\n    pass",
        "heavy = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'torch_geometric',"
        " 'vmas'))",
        "print(heavy)",
        "assert not heavy, heavy",
    ])
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
