"""The report's figures: a registry, one module per figure, and :func:`render`.

A figure is one module beside this file (``fig1_cost``, ``fig4_training``,
``fig5_scaling``, ``fig6_kde``, ``fig7_trajectories``, ``fig_zero_shot``,
``fig_ablation``) with

* a drawing function taking DataFrames with the swarmscale column contract
  (never paths) and an output path *stem*, writing ``<stem>.pdf`` and
  ``<stem>.png`` in the committed style (``swarmscale.mplstyle``, shipped
  with the package);
* ``plot(tables, out_stem, settings)``: that function fed from the tables
  and :class:`~swarmscale.analysis.figures._base.Settings`;
* ``facts(tables, variant)``: the caption sentences with numbers read from
  the tables (:mod:`swarmscale.analysis.report` adds the verdicts of the
  claims that name the figure in ``config/claims.yaml``);

plus one :class:`~swarmscale.analysis.figures.registry.Figure` entry in
:mod:`~swarmscale.analysis.figures.registry` and one caption
``report/captions/<name>.rst``. This package's top level stays light (no
matplotlib): the workflow imports the registry while parsing the DAG. The
shared drawing helpers are in :mod:`swarmscale.analysis.figures._base`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from swarmscale.analysis.figures.registry import (
    FIGURE_NAMES,
    FIGURES,
    Figure,
    figure,
    module_of,
)

if TYPE_CHECKING:
    import pandas as pd

    from swarmscale.config import StudyConfig

__all__ = ["FIGURES", "FIGURE_NAMES", "Figure", "figure", "module_of", "render", "facts"]


def render(name: str, tables: Mapping[str, pd.DataFrame], out_stem: str | Path,
           study: StudyConfig) -> list[Path]:
    """Draw figure ``name`` from ``tables`` with the study's settings.

    The bootstrap generator is seeded with ``report.seed`` and the figure's
    name, so every figure has its own stream and a rerun gives the same files.

    Args:
        name: A figure of :data:`FIGURES`.
        tables: ``{"train"|"eval"|"positions"|"bench": DataFrame}``; only the
            figure's own tables are needed.
        out_stem: Output path without suffix.
        study: The validated study config.

    Returns:
        The written paths.

    Raises:
        KeyError: For an unknown figure name.

    """
    module = module_of(name)
    import numpy as np

    from swarmscale.analysis.figures._base import Settings

    report = study.report
    rng = np.random.default_rng(np.random.SeedSequence([int(report.seed), sum(map(ord, name))]))
    return module.plot(tables, out_stem, Settings.from_study(study, rng))


def facts(name: str, tables: Mapping[str, pd.DataFrame | None], variant: str) -> list[str]:
    """Caption sentences of figure ``name`` (numbers from the tables), one per paragraph.

    Args:
        name: A figure of :data:`FIGURES`.
        tables: The result tables.
        variant: The main variant the single-policy figures draw.

    Returns:
        The sentences, whitespace not yet normalised.

    """
    return module_of(name).facts(tables, variant)
