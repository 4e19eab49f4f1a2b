"""Zero-shot scaling: IQM of the terminal distance against N, main variants and baselines."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np
import pandas as pd

from swarmscale.analysis import stats
from swarmscale.analysis.figures._base import (
    PAPER_VARIANT,
    TASK_LABELS,
    Settings,
    count,
    empty,
    episodes_per_cell,
    is_baseline,
    legend_below,
    note,
    packing_floor_curve,
    plural,
    save,
    sizes_text,
    style,
    tasks_of,
    variant_colors,
)
from swarmscale.tables import n_train_of

FIGURE = {"tables": ("eval",), "category": "Zero-shot scaling", "order": 60}
"""Registry entry (read from the source by :mod:`.registry`, no import): input tables, report
category, position in the report."""

__all__ = ["fig_zero_shot", "zero_shot_panels", "eval_facts", "plot", "facts"]


def _iqm_curve(df: pd.DataFrame, metric: str, rng: np.random.Generator, n_boot: int):
    rows = []
    for n, g in df.groupby("n_agents"):
        mat = stats.seed_episode_matrix(g, metric)
        if np.isfinite(mat).any():
            rows.append((n, *stats.iqm_bootstrap_ci(mat, rng, n_boot)))
    return pd.DataFrame(rows, columns=["n_agents", "iqm", "lo", "hi"])


def _draw_curve(ax, curve: pd.DataFrame, color, label: str, dashed: bool) -> None:
    ax.plot(curve["n_agents"], curve["iqm"], "--" if dashed else "-", marker="o", color=color,
            label=label, markersize=3)
    ax.fill_between(curve["n_agents"], curve["lo"], curve["hi"], color=color, alpha=0.18,
                    linewidth=0)


def _size_markers(ax, n_train: int, label: bool = True) -> None:
    for x, lab in ((n_train, "N_train"), (2 * n_train, "2 x N_train")):
        ax.axvline(x, color="0.5", linestyle=":", linewidth=1)
        if label:
            ax.text(x, 0.98, f" {lab}", transform=ax.get_xaxis_transform(), fontsize=7,
                    va="top", color="0.4")


def _curves(df, variants, metric, rng, n_boot) -> dict[str, tuple[pd.DataFrame, int]]:
    out = {}
    for v in variants:
        sub = df[df["variant"] == v]
        if empty(sub) or metric not in sub:
            continue
        curve = _iqm_curve(sub, metric, rng, n_boot)
        if not curve.empty:
            out[v] = (curve, int(sub["seed"].nunique()))
    return out


def _zero_shot_axes(fig, spec, off_scale: bool):
    """One panel, or a broken-axis pair (top: off-scale curves, bottom: the rest)."""
    if not off_scale:
        return None, fig.add_subplot(spec)
    sub = spec.subgridspec(2, 1, height_ratios=[1, 3], hspace=0.08)
    top = fig.add_subplot(sub[0])
    bottom = fig.add_subplot(sub[1], sharex=top)
    top.spines["bottom"].set_visible(False)
    top.tick_params(axis="x", bottom=False, labelbottom=False)
    kw = dict(marker=[(-1, -0.5), (1, 0.5)], markersize=8, linestyle="none", color="0.3",
              mec="0.3", mew=1, clip_on=False)
    top.plot([0], [0], transform=top.transAxes, **kw)
    bottom.plot([0], [1], transform=bottom.transAxes, **kw)
    return top, bottom


def zero_shot_panels(
    fig, specs, df: pd.DataFrame, tasks: Sequence[str], variants: Sequence[str], metric: str,
    rng: np.random.Generator, n_boot: int, n_train: int, agent_radius: float | None,
    title: str,
) -> dict[str, Any]:
    """Draw one zero-shot panel per task; return the legend handles by label."""
    colors = variant_colors(variants)
    handles: dict[str, Any] = {}
    for spec, task in zip(specs, tasks, strict=True):
        sub = df[df["task"] == task] if not empty(df) else df
        curves = {} if empty(sub) else _curves(sub, variants, metric, rng, n_boot)
        off = [v for v in curves if v == "random"]
        top, ax = _zero_shot_axes(fig, spec, bool(off) and len(curves) > len(off))
        if not curves:
            note(ax, f"no {metric} for {task}")
            continue
        for v, (curve, n_seeds) in curves.items():
            target = top if (top is not None and v in off) else ax
            label = f"{v} ({plural(n_seeds, 'seed')})"
            _draw_curve(target, curve, colors[v], label, dashed=is_baseline(v))
        sizes = sorted(set().union(*[set(c["n_agents"]) for c, _ in curves.values()]))
        if agent_radius is not None and metric == "terminal_distance":
            ax.plot(sizes, packing_floor_curve(sizes, agent_radius), color="0.35",
                    linestyle=(0, (1, 1.5)), linewidth=1.5,
                    label=f"packing floor (N discs of r = {agent_radius:g} m)")
        _size_markers(ax, n_train)
        if top is not None:
            _size_markers(top, n_train, label=False)
            top.set_title(f"{TASK_LABELS.get(task, task)}: {title}")
        else:
            ax.set_title(f"{TASK_LABELS.get(task, task)}: {title}")
        ax.set_xlabel("swarm size N")
        ax.set_ylabel(f"{metric} IQM (95% CI)")
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        if top is not None:
            top.set_ylabel("off scale", fontsize=7, color="0.4")
        for a in (ax, top):
            if a is None:
                continue
            for h, lab in zip(*a.get_legend_handles_labels(), strict=True):
                handles.setdefault(lab, h)
    return handles


def _main_and_baselines(df: pd.DataFrame) -> list[str]:
    present = list(dict.fromkeys(df["variant"]))
    return [v for v in (PAPER_VARIANT, "greedy", "random") if v in present]


def fig_zero_shot(
    eval_df: pd.DataFrame,
    out_stem: str | Path,
    rng: np.random.Generator,
    n_boot: int = 1000,
    n_train: int | None = None,
    metric: str = "terminal_distance",
    variants: Sequence[str] | None = None,
    agent_radius: float | None = None,
    tasks: Sequence[str] | None = None,
    style_path: str | Path | None = None,
) -> list[Path]:
    """eval_df: one row per evaluation episode; IQM of the metric vs N, main variants and baselines.

    One panel per task: the main variant(s), the greedy baseline (dashed) and,
    for the terminal distance, the packing floor
    (:func:`swarmscale.analysis.packing.packing_floor` of N agent discs, computed for
    each N). The random baseline, an order of magnitude above the rest, is
    drawn in a strip above a broken axis, so that the learned policies keep the
    panel's height. Per variant: the interquartile mean over all (seed,
    episode) values at each N with a 95% seed-level bootstrap CI (whole seeds
    resampled, :func:`swarmscale.analysis.stats.iqm_bootstrap_ci`); dotted lines at
    N_train and 2 x N_train; the legend below the panels. Ablation variants
    have their own figures (:func:`fig_ablation`).

    Args:
        eval_df: Evaluation table.
        out_stem: Output path without suffix.
        rng: Generator for the bootstrap.
        n_boot: Bootstrap replicates.
        n_train: Training swarm size (default: the ``n_train`` column).
        metric: Column to plot.
        variants: Variants in plotting order (default: dgql, greedy, random as present).
        agent_radius: Agent disc radius in metres for the packing floor (None: no floor).
        tasks: Tasks, one panel column each (default: those in the data).
        style_path: Matplotlib style file.

    Returns:
        The written paths.

    """
    tasks = tasks_of(eval_df, tasks)
    with style(style_path):
        fig = plt.figure(figsize=(4.4 * len(tasks), 3.8), layout="constrained")
        specs = list(fig.add_gridspec(1, len(tasks)))
        if empty(eval_df):
            for spec in specs:
                note(fig.add_subplot(spec), "no evaluation rows")
            return save(fig, out_stem)
        nt = n_train or n_train_of({"eval": eval_df})
        order = list(variants) if variants is not None else _main_and_baselines(eval_df)
        handles = zero_shot_panels(fig, specs, eval_df, tasks, order, metric, rng, n_boot, nt,
                                    agent_radius, "zero-shot scaling")
        legend_below(fig, handles)
        return save(fig, out_stem)


def plot(tables: Mapping[str, pd.DataFrame], out_stem: str | Path,
         settings: Settings) -> list[Path]:
    """Draw the figure from the ``eval`` table: the study's main variants and baselines."""
    ev = tables.get("eval")
    present = set() if empty(ev) else set(ev["variant"])
    order = [v for v in dict.fromkeys(settings.variants) if v in present] or None
    return fig_zero_shot(ev, out_stem, settings.rng, settings.n_boot, variants=order,
                         agent_radius=settings.agent_radius, tasks=settings.tasks)


def eval_facts(e: pd.DataFrame | None, tail: Sequence[str]) -> list[str]:
    """Caption sentences of an evaluation figure: seeds, sizes, episodes per (task, variant)."""
    if e is None or len(e) == 0:
        return ["No evaluation rows."]
    return [*(f"{task} / {v}: {count(g, 'seed')} seeds, N = {sizes_text(g)}, "
              f"{episodes_per_cell(g, ['seed', 'n_agents'])} episodes per (seed, N)."
              for (task, v), g in e.groupby(["task", "variant"])), *tail]


CURVES = ("Lines: interquartile mean over all (seed, episode) values; bands: "
          "95% seed-level bootstrap CI; dotted: N_train and 2 x N_train.")
"""How an IQM-vs-N curve is made (the zero-shot and ablation captions)."""


def facts(tables: Mapping[str, pd.DataFrame | None], variant: str) -> list[str]:
    """Caption sentences: seeds, sizes and episodes of every variant, how a curve is made."""
    return eval_facts(tables.get("eval"), [CURVES])
