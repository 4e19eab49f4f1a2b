"""Figure 7: one recorded episode's trajectories per swarm size."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd

from swarmscale.analysis.figures._base import (
    PAPER_VARIANT,
    Settings,
    arena,
    draw_geometry,
    empty,
    note,
    save,
    select_variant,
    style,
)
from swarmscale.analysis.figures.fig6_kde import positions_facts

FIGURE = {"tables": ("positions",), "category": "Zero-shot scaling", "order": 50}
"""Registry entry (read from the source by :mod:`.registry`, no import): input tables, report
category, position in the report."""

__all__ = ["fig7_trajectories", "plot", "facts"]


def fig7_trajectories(
    positions: pd.DataFrame,
    out_stem: str | Path,
    sizes: Sequence[int],
    geometry: Mapping[str, Mapping[str, Any]] | None = None,
    task: str = "obstacle_avoidance",
    variant: str = PAPER_VARIANT,
    style_path: str | Path | None = None,
) -> list[Path]:
    """positions: agent positions per step; Figure 7, one episode's trajectories per N.

    For each size the first recorded (seed, episode) in sort order is drawn,
    one colour per agent, star = goal, red circle and cross = obstacle.

    Args:
        positions: Positions table.
        out_stem: Output path without suffix.
        sizes: Swarm sizes, one panel each.
        geometry: :func:`~swarmscale.analysis.figures._base.geometry` of the study
            (None: no goal or obstacle drawn).
        task: Task to draw.
        variant: Variant to draw.
        style_path: Matplotlib style file.

    Returns:
        The written paths.

    """
    geo = (geometry or {}).get(task)
    df = positions if empty(positions) else positions[
        (positions["variant"] == variant) & (positions["task"] == task)]
    sizes = list(sizes)
    with style(style_path):
        fig, axes = plt.subplots(1, len(sizes), figsize=(2.6 * len(sizes), 2.9), squeeze=False)
        for ax, n in zip(axes[0], sizes, strict=True):
            sub = None if empty(df) else df[df["n_agents"] == n]
            if empty(sub):
                note(ax, f"N={n}: no recorded episode")
                continue
            seed, episode = sub[["seed", "episode"]].drop_duplicates().sort_values(
                ["seed", "episode"]).iloc[0]
            ep = sub[(sub["seed"] == seed) & (sub["episode"] == episode)].sort_values("step")
            cmap = plt.get_cmap("turbo")
            agents = sorted(ep["agent"].unique())
            for i, a in enumerate(agents):
                tr = ep[ep["agent"] == a]
                color = cmap(i / max(1, len(agents) - 1))
                ax.plot(tr["x"], tr["y"], color=color, linewidth=0.8)
                ax.plot(tr["x"].iloc[-1:], tr["y"].iloc[-1:], "o", color=color, markersize=2.5)
            draw_geometry(ax, geo)
            arena(ax, df)
            ax.set_title(f"N={n} (seed {seed}, episode {episode})")
            ax.set_xlabel("x (m)")
        axes[0, 0].set_ylabel("y (m)")
        fig.tight_layout()
        return save(fig, out_stem)


def plot(tables: Mapping[str, pd.DataFrame], out_stem: str | Path,
         settings: Settings) -> list[Path]:
    """Draw the figure from the ``positions`` table at ``report.trajectory_sizes``."""
    return fig7_trajectories(tables.get("positions"), out_stem, settings.trajectory_sizes,
                             settings.geometry, variant=settings.variant)


def facts(tables: Mapping[str, pd.DataFrame | None], variant: str) -> list[str]:
    """Caption sentences: what was recorded, and which episode is drawn."""
    return positions_facts(select_variant(tables.get("positions"), variant),
                           "One episode per N (the first recorded seed and episode).")
