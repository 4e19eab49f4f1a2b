"""The package's layers, read from the source (no import runs): which stage may
import which, and no import cycles between modules.

The data flows sim -> policy -> learn -> evaluation -> analysis; ``bench``
measures any of them and the top-level modules (``config``, ``tables``,
``aggregate``, ``compare``, ``cli``) glue them together. Two rules keep the
stages honest: the world (``sim``) knows nothing of ours but ``config``, and the
statistics (``analysis``) read tables only, so they never import the learner or
the simulator.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src" / "swarmscale"


def module_name(path: Path) -> str:
    """``src/swarmscale/sim/env.py`` -> ``swarmscale.sim.env``."""
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> set[str]:
    """Every ``swarmscale`` module ``path`` imports, at any depth of the file.

    ``from swarmscale.analysis import stats`` counts as
    ``swarmscale.analysis.stats`` when that is a module, else as the package.
    """
    known = set(MODULES)
    found: set[str] = set()
    here = module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("swarmscale"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            if not mod.startswith("swarmscale"):
                continue
            for alias in node.names:
                sub = f"{mod}.{alias.name}"
                found.add(sub if sub in known else mod)
    found.discard(here)
    return found


MODULES = {module_name(p): p for p in SRC.rglob("*.py")}
GRAPH = {name: imports_of(path) for name, path in MODULES.items()}


def stage(module: str) -> str:
    """The subpackage of a module (``sim``, ``analysis``, ...) or ``top``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 2 else "top"


def test_the_scan_sees_the_package():
    """Guard against a vacuous pass: the scan finds the stages and real edges."""
    assert {"sim", "policy", "learn", "evaluation", "analysis", "bench"} <= {
        stage(m) for m in MODULES}
    assert "swarmscale.config" in GRAPH["swarmscale.sim.tasks"]
    assert any(stage(t) == "policy" for t in GRAPH["swarmscale.learn.step"])


@pytest.mark.parametrize("module", sorted(m for m in MODULES if stage(m) == "sim"))
def test_sim_imports_nothing_of_ours_but_config(module):
    allowed = {"swarmscale.config", "swarmscale"}
    bad = {t for t in GRAPH[module] if stage(t) != "sim" and t not in allowed}
    assert not bad, f"{module} imports {sorted(bad)}"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if stage(m) == "analysis"))
def test_analysis_never_imports_learn_or_sim(module):
    bad = {t for t in GRAPH[module] if stage(t) in {"learn", "sim"}}
    assert not bad, f"{module} imports {sorted(bad)}"


def test_policy_does_not_import_learning_or_evaluation():
    """The network and its executions stand alone: a checkpoint runs without the learner."""
    bad = {(m, t) for m in MODULES if stage(m) == "policy"
           for t in GRAPH[m] if stage(t) in {"learn", "evaluation", "analysis", "bench"}}
    assert not bad, sorted(bad)


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` as a path ``[a, b, ..., a]``, or None."""
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        colour[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if colour.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in colour and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        colour[node] = 2
        return None

    for node in sorted(graph):
        if node not in colour and (cycle := visit(node)):
            return cycle
    return None


def test_find_cycle_finds_a_planted_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycles():
    packages = {m for m, p in MODULES.items() if p.name == "__init__.py"}
    graph = {m: {t for t in ts if t not in packages} for m, ts in GRAPH.items()}
    assert find_cycle(graph) is None, find_cycle(graph)
