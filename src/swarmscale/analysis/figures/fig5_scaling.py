"""Figure 5: box plots over seeds of the terminal distance and obstacle collisions per N."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd

from swarmscale.analysis.figures._base import (
    PAPER_VARIANT,
    TASK_LABELS,
    Settings,
    empty,
    legend_below,
    note,
    packing_floor_curve,
    plural,
    save,
    select_variant,
    style,
)
from swarmscale.analysis.figures.fig_zero_shot import eval_facts

FIGURE = {"tables": ("eval",), "category": "Zero-shot scaling", "order": 30}
"""Registry entry (read from the source by :mod:`.registry`, no import): input tables, report
category, position in the report."""

__all__ = ["fig5_scaling_boxplots", "plot", "facts"]


def _boxes(ax: plt.Axes, per_seed: pd.DataFrame, col: str, sizes: Sequence[int],
           offset: float = 0.0, width: float = 0.6, color: str = "C0",
           label: str | None = None) -> None:
    data = [per_seed.loc[per_seed["n_agents"] == n, col].dropna().to_numpy() for n in sizes]
    keep = [i for i, d in enumerate(data) if d.size]
    if not keep:
        return
    bp = ax.boxplot([data[i] for i in keep], positions=[i + offset for i in keep],
                    widths=width, patch_artist=True, manage_ticks=False)
    for patch in bp["boxes"]:
        patch.set_facecolor(color)
        patch.set_alpha(0.5)
    for med in bp["medians"]:
        med.set_color("black")
    if label:
        bp["boxes"][0].set_label(label)
    ax.set_xticks(range(len(sizes)))
    ax.set_xticklabels([str(n) for n in sizes])


def fig5_scaling_boxplots(
    eval_df: pd.DataFrame,
    out_stem: str | Path,
    variant: str = PAPER_VARIANT,
    agent_radius: float | None = None,
    style_path: str | Path | None = None,
) -> list[Path]:
    """eval_df: one row per evaluation episode; Figure 5, box plots over seeds per N.

    Panels: Go to Position terminal distance, Obstacle Avoidance terminal
    distance, and obstacle collisions per episode for Obstacle Avoidance, both
    the paper's count (``obstacle_collisions``) and the contact count
    (``obstacle_contacts``). Each box holds one value per training seed: the
    seed's mean over its evaluation episodes at that N. The distance panels
    draw the packing floor of N agent discs (:func:`packing_floor_curve`).

    Args:
        eval_df: Evaluation table.
        out_stem: Output path without suffix.
        variant: Variant to plot.
        agent_radius: Agent disc radius in metres for the packing floor (None: no floor).
        style_path: Matplotlib style file.

    Returns:
        The written paths.

    """
    df = eval_df if empty(eval_df) else eval_df[eval_df["variant"] == variant]
    with style(style_path):
        fig, axes = plt.subplots(1, 3, figsize=(11, 3.6), layout="constrained")
        panels = [("go_to_position", "terminal_distance"),
                  ("obstacle_avoidance", "terminal_distance")]
        for ax, (task, metric) in zip(axes[:2], panels, strict=True):
            sub = None if empty(df) else df[df["task"] == task]
            if empty(sub):
                note(ax, f"no {variant} rows for {task}")
                continue
            per_seed = sub.groupby(["seed", "n_agents"], as_index=False)[metric].mean()
            sizes = sorted(per_seed["n_agents"].unique())
            _boxes(ax, per_seed, metric, sizes)
            if agent_radius is not None:
                ax.plot(range(len(sizes)), packing_floor_curve(sizes, agent_radius), color="0.35",
                        linestyle="none", marker="_", markersize=11, markeredgewidth=1.6,
                        label=f"packing floor (N discs of r = {agent_radius:g} m)")
            ax.set_title(f"{TASK_LABELS[task]} ({plural(per_seed['seed'].nunique(), 'seed')})")
            ax.set_xlabel("swarm size N")
            ax.set_ylabel("terminal mean distance to goal (m)")
        ax = axes[2]
        sub = None if empty(df) else df[df["task"] == "obstacle_avoidance"]
        counts = [c for c in ("obstacle_collisions", "obstacle_contacts")
                  if not empty(sub) and c in sub and sub[c].notna().any()]
        if not counts:
            note(ax, "no obstacle collision counts")
        else:
            per_seed = sub.groupby(["seed", "n_agents"], as_index=False)[counts].mean()
            sizes = sorted(per_seed["n_agents"].unique())
            width = 0.8 / len(counts)
            for i, c in enumerate(counts):
                off = (i - (len(counts) - 1) / 2) * width
                label = {"obstacle_collisions": "paper count (d <= R)",
                         "obstacle_contacts": "contact count"}[c]
                _boxes(ax, per_seed, c, sizes, offset=off, width=width * 0.9, color=f"C{i + 1}",
                       label=label)
            ax.set_title("Obstacle Avoidance: obstacle collisions")
            ax.set_xlabel("swarm size N")
            ax.set_ylabel("collisions per episode")
        handles: dict[str, Any] = {}
        for ax in axes:
            for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
                handles.setdefault(lab, h)
        legend_below(fig, handles)
        return save(fig, out_stem)


def plot(tables: Mapping[str, pd.DataFrame], out_stem: str | Path,
         settings: Settings) -> list[Path]:
    """Draw the figure from the ``eval`` table."""
    return fig5_scaling_boxplots(tables.get("eval"), out_stem, settings.variant,
                                 agent_radius=settings.agent_radius)


def facts(tables: Mapping[str, pd.DataFrame | None], variant: str) -> list[str]:
    """Caption sentences: seeds, sizes and episodes of the main variant, how a box is made."""
    return eval_facts(select_variant(tables.get("eval"), variant), [
        "Each box: one value per seed, the seed's mean over its episodes. "
        "Collisions: paper count (centre distance <= R) and contact count "
        "(<= R + agent radius + margin)."])
