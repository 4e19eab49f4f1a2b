"""Figure 6: kernel density of the agents' positions per swarm size and task."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from swarmscale.analysis.figures._base import (
    PAPER_VARIANT,
    TASK_LABELS,
    Settings,
    arena,
    count,
    draw_geometry,
    empty,
    episodes_per_cell,
    note,
    save,
    select_variant,
    sizes_text,
    style,
    tasks_of,
)

FIGURE = {"tables": ("positions",), "category": "Zero-shot scaling", "order": 40}
"""Registry entry (read from the source by :mod:`.registry`, no import): input tables, report
category, position in the report."""

__all__ = ["fig6_kde", "plot", "facts", "positions_facts"]


def fig6_kde(
    positions: pd.DataFrame,
    out_stem: str | Path,
    rng: np.random.Generator,
    sizes: Sequence[int],
    geometry: Mapping[str, Mapping[str, Any]] | None = None,
    tasks: Sequence[str] | None = None,
    max_points: int = 4000,
    variant: str = PAPER_VARIANT,
    style_path: str | Path | None = None,
) -> list[Path]:
    """positions: agent positions per step; Figure 6, KDE of positions per (N, task).

    Rows are sizes (top to bottom), columns tasks. Each panel is a filled
    ``seaborn.kdeplot`` of all recorded (x, y) of that task and size, pooled
    over seeds, episodes, steps and agents (subsampled to ``max_points`` with
    ``rng``), with the goal (star) and obstacle (red circle, cross).

    Args:
        positions: Positions table (``task, variant, seed, n_agents, episode,
            step, agent, x, y``).
        out_stem: Output path without suffix.
        rng: Generator for the subsample.
        sizes: Swarm sizes, one row each.
        geometry: :func:`~swarmscale.analysis.figures._base.geometry` of the study
            (None: no goal or obstacle drawn).
        tasks: Tasks, one column each (default: those in the data).
        max_points: Points per panel fed to the KDE.
        variant: Variant to plot.
        style_path: Matplotlib style file.

    Returns:
        The written paths.

    """
    import seaborn as sns

    geo = geometry or {}
    df = positions if empty(positions) else positions[positions["variant"] == variant]
    sizes = list(sizes)
    tasks = tasks_of(df, tasks)
    with style(style_path):
        fig, axes = plt.subplots(len(sizes), len(tasks), squeeze=False,
                                 figsize=(2.6 * len(tasks), 2.5 * len(sizes)))
        for r, n in enumerate(sizes):
            for c, task in enumerate(tasks):
                ax = axes[r, c]
                sub = None if empty(df) else df[(df["task"] == task) & (df["n_agents"] == n)]
                if empty(sub) or len(sub) < 3:
                    note(ax, f"N={n}: no positions for {task}")
                    continue
                if len(sub) > max_points:
                    sub = sub.iloc[np.sort(rng.choice(len(sub), max_points, replace=False))]
                try:
                    sns.kdeplot(x=sub["x"].astype(float), y=sub["y"].astype(float), fill=True,
                                ax=ax, cmap="viridis", thresh=0.02, levels=10)
                except (ValueError, np.linalg.LinAlgError) as exc:
                    note(ax, f"N={n}: KDE failed ({exc})")
                    continue
                draw_geometry(ax, geo.get(task))
                arena(ax, df[df["task"] == task])
                ax.set_title(f"{TASK_LABELS.get(task, task)}, N={n}")
                ax.set_xlabel("x (m)")
                ax.set_ylabel("y (m)")
        fig.tight_layout()
        return save(fig, out_stem)


def plot(tables: Mapping[str, pd.DataFrame], out_stem: str | Path,
         settings: Settings) -> list[Path]:
    """Draw the figure from the ``positions`` table at ``report.kde_sizes``."""
    return fig6_kde(tables.get("positions"), out_stem, settings.rng, settings.kde_sizes,
                    settings.geometry, variant=settings.variant, tasks=settings.tasks)



def positions_facts(p: pd.DataFrame | None, last: str) -> list[str]:
    """Caption sentences of a positions figure: sizes, seeds, episodes and steps per task."""
    if p is None or len(p) == 0:
        return ["No recorded positions."]
    text = [f"{task}: N = {sizes_text(g)}; {count(g, 'seed')} seeds, "
            f"{episodes_per_cell(g, ['seed', 'n_agents'])} recorded episodes "
            f"per (seed, N), {count(g, 'step')} steps." for task, g in p.groupby("task")]
    return [*text, last]


def facts(tables: Mapping[str, pd.DataFrame | None], variant: str) -> list[str]:
    """Caption sentences: what was recorded, and that the KDE pools it."""
    return positions_facts(select_variant(tables.get("positions"), variant),
                           "KDE of all recorded positions (pooled over seeds, episodes, steps "
                           "and agents).")
