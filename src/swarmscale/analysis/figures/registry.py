"""Which figures exist: name, input tables, report category. Light to import.

The workflow imports this module while it parses the DAG (``report.smk``
writes one ``figure_<name>`` rule per entry, ``common.smk`` lists the
outputs), so it imports neither matplotlib nor torch; the drawing code of a
figure lives in its own module, :mod:`swarmscale.analysis.figures.<module>`,
imported only when the figure is drawn or captioned.

Adding a figure: one module beside this one with a ``FIGURE`` declaration,
``plot()`` and ``facts()`` (see :mod:`swarmscale.analysis.figures`), and one
caption ``report/captions/<name>.rst``; :func:`discover` finds the module. The
claims it illustrates may name it (``figures: [<name>]`` in
``config/claims.yaml``).
"""

from __future__ import annotations

import ast
import importlib
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = ["Figure", "FIGURES", "discover", "FIGURE_NAMES", "figure", "module_of"]


@dataclass(frozen=True)
class Figure:
    """One figure of the report.

    Attributes:
        name: Output file stem (``results/figures/<name>.{pdf,png}``), caption
            file stem and the figure's name in ``config/claims.yaml``.
        tables: Aggregated tables it is drawn from (``results/tables/<table>.parquet``).
        category: Category of the Snakemake report the figure is filed under.
        module: Module under :mod:`swarmscale.analysis.figures` with its
            ``plot()`` and ``facts()``.
        own_rule: Whether a ``figure_<name>`` rule draws it from the whole
            tables; ``False`` for the ablation figure, which ``ablation_group``
            draws once per group.

    """

    name: str
    tables: tuple[str, ...]
    category: str
    module: str
    own_rule: bool = True


def _declared(path: Path) -> dict[str, Any] | None:
    """The ``FIGURE = {...}`` literal of a figure module, read with :mod:`ast` (no import)."""
    for node in ast.parse(path.read_text(), filename=str(path)).body:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1
                and isinstance(node.targets[0], ast.Name) and node.targets[0].id == "FIGURE"):
            try:
                return ast.literal_eval(node.value)
            except ValueError as err:
                raise ValueError(f"{path.name}: FIGURE must be a literal dict ({err})") from None
    return None


def discover(directory: Path = Path(__file__).parent) -> tuple[Figure, ...]:
    """Every figure module of ``directory``, in report order.

    A module is a figure when it declares ``FIGURE = {"tables": (...), "category": ...,
    "order": ...}`` (optionally ``"own_rule": False``) at its top level; its name is the
    module name. Reading the literal from the source keeps this light enough for DAG
    parsing: no figure module (and so no matplotlib) is imported.

    Raises:
        ValueError: A ``FIGURE`` declaration is not a literal or misses a key.
    """
    found = []
    for path in sorted(directory.glob("*.py")):
        if path.name.startswith("_") or path.stem == "registry":
            continue
        spec = _declared(path)
        if spec is None:
            continue
        missing = {"tables", "category", "order"} - set(spec)
        extra = set(spec) - {"tables", "category", "order", "own_rule"}
        if missing or extra:
            raise ValueError(f"{path.name}: FIGURE needs tables, category, order (and may have "
                             f"own_rule); missing {sorted(missing)}, unknown {sorted(extra)}")
        found.append((spec["order"], Figure(path.stem, tuple(spec["tables"]), spec["category"],
                                            path.stem, bool(spec.get("own_rule", True)))))
    return tuple(fig for _, fig in sorted(found, key=lambda item: (item[0], item[1].name)))


FIGURES: tuple[Figure, ...] = discover()
"""Every figure, in report order."""

FIGURE_NAMES: tuple[str, ...] = tuple(f.name for f in FIGURES if f.own_rule)
"""Figures with their own ``figure_<name>`` rule (the ablation figure has one per group)."""

_BY_NAME = {f.name: f for f in FIGURES}


def figure(name: str) -> Figure:
    """The registry entry of figure ``name``.

    Raises:
        KeyError: For an unknown name, listing the known ones.

    """
    try:
        return _BY_NAME[name]
    except KeyError:
        raise KeyError(f"figure {name!r}: unknown; known: {sorted(_BY_NAME)}") from None


def module_of(name: str) -> ModuleType:
    """Import and return the drawing module of figure ``name`` (imports matplotlib)."""
    return importlib.import_module(f"swarmscale.analysis.figures.{figure(name).module}")
