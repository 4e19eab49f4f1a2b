"""Figure 4: TD loss and collective return per training episode, mean over seeds with a CI."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from swarmscale.analysis import stats
from swarmscale.analysis.figures._base import (
    PAPER_VARIANT,
    TASK_LABELS,
    Settings,
    count,
    empty,
    note,
    plural,
    save,
    select_variant,
    style,
    tasks_of,
)

FIGURE = {"tables": ("train",), "category": "Training", "order": 20}
"""Registry entry (read from the source by :mod:`.registry`, no import): input tables, report
category, position in the report."""

__all__ = ["fig4_training", "plot", "facts"]


def fig4_training(
    train: pd.DataFrame,
    out_stem: str | Path,
    rng: np.random.Generator,
    n_boot: int = 1000,
    variant: str = PAPER_VARIANT,
    tasks: tuple[str, ...] | None = None,
    style_path: str | Path | None = None,
) -> list[Path]:
    """train: one row per training episode; Figure 4, TD loss and return per episode.

    Rows are tasks, columns are ``td_loss`` and ``collective_return``; the line
    is the mean over seeds and the band a 95% bootstrap CI resampling seeds.

    Args:
        train: Training table.
        out_stem: Output path without suffix.
        rng: Generator for the bootstrap.
        n_boot: Bootstrap replicates.
        variant: Variant to plot.
        tasks: Tasks, one row each (default: those in the data).
        style_path: Matplotlib style file.

    Returns:
        The written paths.

    """
    metrics = [("td_loss", "TD loss"), ("collective_return", "collective return")]
    df = train if empty(train) else train[train["variant"] == variant]
    tasks = tasks_of(df, tasks)
    with style(style_path):
        fig, axes = plt.subplots(len(tasks), 2, figsize=(8, 2.6 * len(tasks)), squeeze=False)
        for r, task in enumerate(tasks):
            sub = None if empty(df) else df[df["task"] == task]
            for c, (metric, label) in enumerate(metrics):
                ax = axes[r, c]
                if empty(sub) or metric not in sub or sub[metric].notna().sum() == 0:
                    note(ax, f"no {metric} for {variant} / {task}")
                    continue
                mat = sub.pivot_table(index="seed", columns="episode", values=metric,
                                      aggfunc="mean", dropna=False)
                mean, lo, hi = stats.mean_bootstrap_ci(mat.to_numpy(float), rng, n_boot)
                ep = mat.columns.to_numpy()
                ax.plot(ep, mean, color=f"C{c}")
                ax.fill_between(ep, lo, hi, color=f"C{c}", alpha=0.25, linewidth=0)
                ax.set_title(f"{TASK_LABELS.get(task, task)}: {label} "
                             f"({plural(mat.shape[0], 'seed')})")
                ax.set_xlabel("episode")
                ax.set_ylabel(label)
        fig.tight_layout()
        return save(fig, out_stem)


def plot(tables: Mapping[str, pd.DataFrame], out_stem: str | Path,
         settings: Settings) -> list[Path]:
    """Draw the figure from the ``train`` table."""
    return fig4_training(tables.get("train"), out_stem, settings.rng, settings.n_boot,
                         settings.variant, settings.tasks)


def facts(tables: Mapping[str, pd.DataFrame | None], variant: str) -> list[str]:
    """Caption sentences: seeds and episodes per task."""
    t = select_variant(tables.get("train"), variant)
    text = [] if t is not None and len(t) else [f"No training rows for {variant}."]
    for task, g in ([] if t is None else t.groupby("task")):
        text.append(f"{task}: {count(g, 'seed')} seeds x {count(g, 'episode')} episodes; "
                    "line = mean over seeds, band = 95% bootstrap CI over seeds.")
    return text
