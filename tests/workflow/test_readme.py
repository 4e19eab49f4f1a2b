"""The README's pictures and commands match the workflow they describe."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def edges(mermaid: str) -> set[tuple[str, str]]:
    """``{(source rule, target rule)}`` of a Mermaid flowchart from ``--rulegraph mermaid-js``."""
    names = dict(re.findall(r"^\s*(id\d+)\[(\w+)\]", mermaid, re.M))
    return {(names[a], names[b]) for a, b in re.findall(r"^\s*(id\d+) --> (id\d+)", mermaid, re.M)}


def test_edges_reads_a_small_graph():
    text = "flowchart TB\n\tid0[all]\n\tid1[train]\n\tid1 --> id0\n"
    assert edges(text) == {("train", "all")}


@pytest.mark.slow
def test_readme_rule_graph_is_the_workflow_s():
    block = re.search(r"```mermaid\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert block, "README: the mermaid rule graph is missing"
    drawn = subprocess.run(
        [sys.executable, "-m", "snakemake", "--rulegraph", "mermaid-js", "--cores", "1"],
        cwd=ROOT, capture_output=True, text=True, check=True).stdout
    assert edges(drawn), "snakemake drew no edges"
    assert edges(block.group(1)) == edges(drawn), "README rule graph is stale: run make rulegraph"
