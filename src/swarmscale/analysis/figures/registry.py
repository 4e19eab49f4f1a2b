"""Which figures exist: name, input tables, report category. Light to import.

The workflow imports this module while it parses the DAG (``report.smk``
writes one ``figure_<name>`` rule per entry, ``common.smk`` lists the
outputs), so it imports neither matplotlib nor torch; the drawing code of a
figure lives in its own module, :mod:`swarmscale.analysis.figures.<module>`,
imported only when the figure is drawn or captioned.

Adding a figure: one module beside this one with ``plot()`` and ``facts()``
(see :mod:`swarmscale.analysis.figures`), one :class:`Figure` entry here, one
caption ``report/captions/<name>.rst``, and ``figures: [<name>]`` on the
claims it illustrates in ``config/claims.yaml``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType

__all__ = ["Figure", "FIGURES", "FIGURE_NAMES", "figure", "module_of"]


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


FIGURES: tuple[Figure, ...] = (
    Figure("fig1_cost", ("bench",), "Cost", "fig1_cost"),
    Figure("fig4_training", ("train",), "Training", "fig4_training"),
    Figure("fig5_scaling", ("eval",), "Zero-shot scaling", "fig5_scaling"),
    Figure("fig6_kde", ("positions",), "Zero-shot scaling", "fig6_kde"),
    Figure("fig7_trajectories", ("positions",), "Zero-shot scaling", "fig7_trajectories"),
    Figure("fig_zero_shot", ("eval",), "Zero-shot scaling", "fig_zero_shot"),
    Figure("fig_ablation", ("eval",), "Ablations", "fig_ablation", own_rule=False),
)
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
