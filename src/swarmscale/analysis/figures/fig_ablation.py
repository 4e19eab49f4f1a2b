"""Ablations: IQM of the terminal distance against N per variant, one row per group."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from swarmscale.analysis.figures._base import (
    PAPER_VARIANT,
    Settings,
    empty,
    legend_below,
    note,
    ordered_variants,
    save,
    style,
    tasks_of,
)
from swarmscale.analysis.figures.fig_zero_shot import CURVES, eval_facts, zero_shot_panels
from swarmscale.tables import n_train_of

FIGURE = {"tables": ("eval",), "category": "Ablations", "order": 70, "own_rule": False}
"""Registry entry (read from the source by :mod:`.registry`, no import): input tables, report
category, position in the report."""

__all__ = ["fig_ablation", "plot", "facts"]


def fig_ablation(
    eval_df: pd.DataFrame,
    group_variants: Mapping[str, Sequence[str]],
    out_stem: str | Path,
    rng: np.random.Generator,
    n_boot: int = 1000,
    n_train: int | None = None,
    metric: str = "terminal_distance",
    base: str = PAPER_VARIANT,
    agent_radius: float | None = None,
    tasks: Sequence[str] | None = None,
    style_path: str | Path | None = None,
) -> list[Path]:
    """eval_df: one row per evaluation episode; IQM vs N per variant for each ablation group.

    One row of panels per group (columns: tasks); each panel shows ``base``,
    the group's variants (one colour each, :func:`variant_colors`), the greedy
    baseline when evaluated (dashed: the negative control) and the packing
    floor; the legend sits below the panels. Variants absent from the data
    are skipped and named in the panel's title.

    Args:
        eval_df: Evaluation table.
        group_variants: ``{group name: [variant, ...]}`` (``config["ablations"]["groups"]``).
        out_stem: Output path without suffix.
        rng: Generator for the bootstrap.
        n_boot: Bootstrap replicates.
        n_train: Training swarm size (default: the ``n_train`` column).
        metric: Column to plot.
        base: Reference variant drawn in every panel.
        agent_radius: Agent disc radius in metres for the packing floor (None: no floor).
        tasks: Tasks, one panel column each (default: those in the data).
        style_path: Matplotlib style file.

    Returns:
        The written paths.

    """
    groups = dict(group_variants) or {"(no ablation groups)": []}
    tasks = tasks_of(eval_df, tasks)
    with style(style_path):
        fig = plt.figure(figsize=(4.4 * len(tasks), 3.3 * len(groups)), layout="constrained")
        grid = fig.add_gridspec(len(groups), len(tasks))
        nt = n_train or (None if empty(eval_df) else n_train_of({"eval": eval_df}))
        handles: dict[str, Any] = {}
        for r, (group, variants) in enumerate(groups.items()):
            wanted = [base, *[v for v in variants if v != base]]
            present = [] if empty(eval_df) else ordered_variants(eval_df, wanted)
            if empty(eval_df) or not present:
                for c in range(len(tasks)):
                    note(fig.add_subplot(grid[r, c]),
                          f"{group}: no data for {', '.join(wanted) or 'any variant'}")
                continue
            missing = [v for v in wanted if v not in present]
            shown = present + (["greedy"] if "greedy" in set(eval_df["variant"]) else [])
            title = group + (f" (missing: {', '.join(missing)})" if missing else "")
            handles.update(zero_shot_panels(
                fig, [grid[r, c] for c in range(len(tasks))], eval_df, tasks, shown, metric,
                rng, n_boot, nt, agent_radius, title))
        legend_below(fig, handles)
        return save(fig, out_stem)


def plot(tables: Mapping[str, pd.DataFrame], out_stem: str | Path,
         settings: Settings) -> list[Path]:
    """Draw every enabled ablation group from the ``eval`` table."""
    return fig_ablation(tables.get("eval"), settings.groups, out_stem, settings.rng,
                        settings.n_boot, agent_radius=settings.agent_radius, tasks=settings.tasks)


def facts(tables: Mapping[str, pd.DataFrame | None], variant: str) -> list[str]:
    """Caption sentences: seeds, sizes and episodes of every variant, how a curve is made."""
    return eval_facts(tables.get("eval"), [CURVES])
