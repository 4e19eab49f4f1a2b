"""The paper's figures (and two beyond it) from the result tables.

One function per figure. Each takes DataFrames with the swarmscale column
contract (never paths to read) plus an output path *stem* and writes
``<stem>.pdf`` and ``<stem>.png`` with the committed style
``report/swarmscale.mplstyle``. A size, task or variant missing from the data
leaves its panel with a note instead of failing. The backend is Agg, and the
PDF carries no creation date, so the same data gives the same files.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from swarmscale.analysis import stats  # noqa: E402

logger = logging.getLogger(__name__)

__all__ = [
    "TASKS",
    "TASK_LABELS",
    "BASELINES",
    "STYLE",
    "geometry_from_config",
    "fit_cost",
    "fig1_cost",
    "fig4_training",
    "fig5_scaling_boxplots",
    "fig6_kde",
    "fig7_trajectories",
    "fig_zero_shot",
    "fig_ablation",
    "FIGURES",
    "render",
]

TASKS = ("go_to_position", "obstacle_avoidance")
TASK_LABELS = {"go_to_position": "Go to Position", "obstacle_avoidance": "Obstacle Avoidance"}
BASELINES = ("random", "greedy")
PAPER_VARIANT = "dgql"
SWEEP_CODES = {"n_agents": "n", "hidden": "d", "k": "k"}  # bench.parquet ``sweep`` labels
STYLE = Path(__file__).resolve().parents[2] / "report" / "swarmscale.mplstyle"
DEFAULT_GEOMETRY = {
    "go_to_position": {"goal": (-0.8, 0.8), "obstacle_center": None, "obstacle_radius": None},
    "obstacle_avoidance": {"goal": (-0.8, 0.8), "obstacle_center": (-0.1, 0.1),
                           "obstacle_radius": 0.2},
}


# --------------------------------------------------------------------------- helpers


def _style(style: str | Path | None) -> Any:
    path = Path(style) if style is not None else STYLE
    if path.is_file():
        return plt.style.context(str(path))
    logger.warning("matplotlib style %s not found; using matplotlib defaults", path)
    return plt.style.context("default")


def _save(fig: plt.Figure, out_stem: str | Path) -> list[Path]:
    stem = Path(out_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_name(stem.name + ".pdf"), stem.with_name(stem.name + ".png")]
    fig.savefig(paths[0], metadata={"CreationDate": None, "Producer": None})
    fig.savefig(paths[1], metadata={"Software": None})
    plt.close(fig)
    logger.info("wrote %s", ", ".join(map(str, paths)))
    return paths


def _note(ax: plt.Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=8,
            color="0.4", wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)


def _tasks(df: pd.DataFrame | None) -> list[str]:
    present = set() if df is None or "task" not in df else set(df["task"].unique())
    return [t for t in TASKS if t in present] or list(TASKS)


def _empty(df: pd.DataFrame | None) -> bool:
    return df is None or len(df) == 0


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _n_train(df: pd.DataFrame, default: int = 10) -> int:
    if "n_train" in df.columns and df["n_train"].notna().any():
        return int(df["n_train"].dropna().mode().iloc[0])
    return default


def geometry_from_config(config: Mapping[str, Any] | None) -> dict[str, dict[str, Any]]:
    """Goal and obstacle of each task from ``config["tasks"]``, else the paper's defaults.

    Args:
        config: The run config (may be ``None``).

    Returns:
        ``{task: {"goal": (x, y), "obstacle_center": (x, y) | None,
        "obstacle_radius": float | None}}``.

    """
    geo = {t: dict(v) for t, v in DEFAULT_GEOMETRY.items()}
    tasks = (config or {}).get("tasks") or {}
    for task, spec in tasks.items():
        g = geo.setdefault(task, {"goal": (-0.8, 0.8), "obstacle_center": None,
                                  "obstacle_radius": None})
        for key in ("goal", "obstacle_center", "obstacle_radius"):
            if spec and spec.get(key) is not None:
                g[key] = tuple(spec[key]) if key != "obstacle_radius" else float(spec[key])
    return geo


def _draw_geometry(ax: plt.Axes, geo: Mapping[str, Any]) -> None:
    gx, gy = geo["goal"]
    ax.plot([gx], [gy], marker="*", markersize=12, color="black", linestyle="none",
            label="goal", zorder=5)
    if geo.get("obstacle_center") is not None:
        ox, oy = geo["obstacle_center"]
        r = geo.get("obstacle_radius") or 0.2
        ax.add_patch(Circle((ox, oy), r, facecolor="red", alpha=0.25, edgecolor="red", zorder=4))
        ax.plot([ox], [oy], marker="x", markersize=8, color="red", linestyle="none",
                label="obstacle", zorder=5)


def _arena(ax: plt.Axes, xy: pd.DataFrame | None = None) -> None:
    """Square limits: the 2 x 2 m arena, widened if agents leave it (VMAS has no walls)."""
    lim = 1.0
    if xy is not None and len(xy):
        lim = max(lim, 1.05 * float(np.nanquantile(np.abs(xy[["x", "y"]].to_numpy(float)),
                                                   0.995)))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")


# --------------------------------------------------------------------------- Figure 1


def fit_cost(bench: pd.DataFrame) -> pd.DataFrame:
    """bench: rows of the cost table; least-squares ``median_s = a * theory_cost + b`` per group.

    Args:
        bench: Needs ``path``, ``median_s``, ``theory_cost`` (``method`` and
            ``device`` optional; each combination is fitted on its own).

    Returns:
        One row per (path, method, device) with ``fit_a``, ``fit_b``, ``fit_r2``.

    """
    keys = [c for c in ("path", "method", "device") if c in bench.columns]
    out = []
    for key, g in bench.groupby(keys):
        x, y = g["theory_cost"].to_numpy(float), g["median_s"].to_numpy(float)
        if len(g) >= 2 and np.ptp(x) > 0:
            a, b = np.polyfit(x, y, 1)
            ss_res = float(np.sum((y - (a * x + b)) ** 2))
            ss_tot = float(np.sum((y - y.mean()) ** 2))
            r2 = 1 - ss_res / ss_tot if ss_tot > 0 else float("nan")
        else:
            a = b = r2 = float("nan")
        key = key if isinstance(key, tuple) else (key,)
        out.append({**dict(zip(keys, key, strict=True)), "fit_a": a, "fit_b": b, "fit_r2": r2})
    return pd.DataFrame(out)


def fig1_cost(
    bench: pd.DataFrame,
    out_stem: str | Path,
    fits: pd.DataFrame | None = None,
    reference: Mapping[str, int] | None = None,
    style: str | Path | None = None,
) -> list[Path]:
    """bench: cost table rows; Figure 1, inference time vs N, vs d and vs k with the theory fit.

    Each panel varies one of ``n_agents``, ``hidden`` (d), ``k``: it takes the
    rows of that sweep when the table has a ``sweep`` column (``n | d | k``),
    else the rows where the other parameters (and ``layers``) sit at their
    reference value (default: the most common value, the grid's centre).
    Axes are log-log when the swept values span more than a factor 30. Markers are the measured
    median (IQR error bars), lines the fitted ``a * K (N d^2 + E d) + b``.

    Args:
        bench: Cost benchmark table.
        out_stem: Output path without suffix.
        fits: Per (path, method, device) ``fit_a``/``fit_b``/``fit_r2``; default: the
            ``fit_*`` columns of ``bench`` if present, else :func:`fit_cost`.
        reference: Reference values, e.g. ``{"n_agents": 20, "hidden": 32, "k": 5}``.
        style: Matplotlib style file (default: the committed one).

    Returns:
        The written paths.

    """
    sweeps = [("n_agents", "swarm size N"), ("hidden", "hidden width d"),
              ("k", "neighbours k")]
    with _style(style):
        fig, axes = plt.subplots(1, 3, figsize=(9, 3))
        if _empty(bench):
            for ax in axes:
                _note(ax, "no benchmark rows")
            return _save(fig, out_stem)
        keys = [c for c in ("path", "method", "device") if c in bench.columns]
        if fits is None:
            if {"fit_a", "fit_b"} <= set(bench.columns):
                fits = bench.groupby(keys)[["fit_a", "fit_b"] + (
                    ["fit_r2"] if "fit_r2" in bench.columns else [])].first().reset_index()
            else:
                fits = fit_cost(bench)
        ref = {c: bench[c].mode().iloc[0] for c, _ in sweeps if c in bench.columns}
        ref.update(reference or {})
        for ax, (col, label) in zip(axes, sweeps, strict=True):
            if col not in bench.columns:
                _note(ax, f"column {col} missing")
                continue
            if "sweep" in bench.columns:  # one-factor-at-a-time grid labels its rows
                sub = bench[bench["sweep"] == SWEEP_CODES[col]]
            else:
                mask = np.ones(len(bench), bool)
                for other in (*[o for o, _ in sweeps if o != col], "layers"):
                    if other in bench.columns:
                        mask &= (bench[other] == bench[other].mode().iloc[0]
                                 if other not in ref else bench[other] == ref[other]).to_numpy()
                sub = bench[mask]
            if sub[col].nunique() < 2:
                _note(ax, f"no sweep over {col}")
                continue
            for i, (key, g) in enumerate(sub.groupby(keys)):
                key = key if isinstance(key, tuple) else (key,)
                name = " / ".join(map(str, key))
                agg = {"median_s": ("median_s", "median")}
                for extra in ("iqr_s", "theory_cost"):
                    if extra in g:
                        agg[extra] = (extra, "median")
                g = g.groupby(col, as_index=False).agg(**agg).sort_values(col)
                color = f"C{i}"
                yerr = g["iqr_s"] / 2 * 1e3 if "iqr_s" in g else None
                ax.errorbar(g[col], g["median_s"] * 1e3, yerr=yerr, fmt="o", color=color,
                            label=name)
                if "theory_cost" not in g:
                    continue
                f = fits
                for k, v in zip(keys, key, strict=True):
                    f = f[f[k] == v]
                if len(f) and np.isfinite(f["fit_a"].iloc[0]):
                    a, b = float(f["fit_a"].iloc[0]), float(f["fit_b"].iloc[0])
                    ax.plot(g[col], (a * g["theory_cost"] + b) * 1e3, "-", color=color)
            if sub[col].max() / max(sub[col].min(), 1e-12) > 30:
                ax.set_xscale("log")
            t = sub["median_s"][sub["median_s"] > 0]
            if len(t) and t.max() / t.min() > 30:
                ax.set_yscale("log")
            ax.set_xlabel(label)
            ax.set_ylabel("forward time (ms)")
            fixed = ", ".join(f"{o}={sub[o].mode().iloc[0]}" for o, _ in sweeps
                              if o != col and o in sub)
            ax.set_title(f"vs {label} ({fixed})")
        handles, labels = axes[0].get_legend_handles_labels()
        if handles:
            fig.legend(handles, labels, loc="lower center", ncol=min(5, len(handles)),
                       bbox_to_anchor=(0.5, 0.0))
        fig.suptitle("Inference cost: markers measured (median, IQR), lines fitted "
                     "a K(N d^2 + E d) + b")
        fig.tight_layout(rect=(0, 0.1 if handles else 0, 1, 1))
        return _save(fig, out_stem)


# --------------------------------------------------------------------------- Figure 4


def fig4_training(
    train: pd.DataFrame,
    out_stem: str | Path,
    rng: np.random.Generator,
    n_boot: int = 1000,
    variant: str = PAPER_VARIANT,
    style: str | Path | None = None,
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
        style: Matplotlib style file.

    Returns:
        The written paths.

    """
    metrics = [("td_loss", "TD loss"), ("collective_return", "collective return")]
    df = train if _empty(train) else train[train["variant"] == variant]
    tasks = _tasks(df)
    with _style(style):
        fig, axes = plt.subplots(len(tasks), 2, figsize=(8, 2.6 * len(tasks)), squeeze=False)
        for r, task in enumerate(tasks):
            sub = None if _empty(df) else df[df["task"] == task]
            for c, (metric, label) in enumerate(metrics):
                ax = axes[r, c]
                if _empty(sub) or metric not in sub or sub[metric].notna().sum() == 0:
                    _note(ax, f"no {metric} for {variant} / {task}")
                    continue
                mat = sub.pivot_table(index="seed", columns="episode", values=metric,
                                      aggfunc="mean", dropna=False)
                mean, lo, hi = stats.mean_bootstrap_ci(mat.to_numpy(float), rng, n_boot)
                ep = mat.columns.to_numpy()
                ax.plot(ep, mean, color=f"C{c}")
                ax.fill_between(ep, lo, hi, color=f"C{c}", alpha=0.25, linewidth=0)
                ax.set_title(f"{TASK_LABELS.get(task, task)}: {label} "
                             f"({_plural(mat.shape[0], 'seed')})")
                ax.set_xlabel("episode")
                ax.set_ylabel(label)
        fig.tight_layout()
        return _save(fig, out_stem)


# --------------------------------------------------------------------------- Figure 5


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
    style: str | Path | None = None,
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
        style: Matplotlib style file.

    Returns:
        The written paths.

    """
    df = eval_df if _empty(eval_df) else eval_df[eval_df["variant"] == variant]
    with _style(style):
        fig, axes = plt.subplots(1, 3, figsize=(11, 3.6), layout="constrained")
        panels = [("go_to_position", "terminal_distance"),
                  ("obstacle_avoidance", "terminal_distance")]
        for ax, (task, metric) in zip(axes[:2], panels, strict=True):
            sub = None if _empty(df) else df[df["task"] == task]
            if _empty(sub):
                _note(ax, f"no {variant} rows for {task}")
                continue
            per_seed = sub.groupby(["seed", "n_agents"], as_index=False)[metric].mean()
            sizes = sorted(per_seed["n_agents"].unique())
            _boxes(ax, per_seed, metric, sizes)
            if agent_radius is not None:
                ax.plot(range(len(sizes)), packing_floor_curve(sizes, agent_radius), color="0.35",
                        linestyle="none", marker="_", markersize=11, markeredgewidth=1.6,
                        label=f"packing floor (N discs of r = {agent_radius:g} m)")
            ax.set_title(f"{TASK_LABELS[task]} ({_plural(per_seed['seed'].nunique(), 'seed')})")
            ax.set_xlabel("swarm size N")
            ax.set_ylabel("terminal mean distance to goal (m)")
        ax = axes[2]
        sub = None if _empty(df) else df[df["task"] == "obstacle_avoidance"]
        counts = [c for c in ("obstacle_collisions", "obstacle_contacts")
                  if not _empty(sub) and c in sub and sub[c].notna().any()]
        if not counts:
            _note(ax, "no obstacle collision counts")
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
        _legend_below(fig, handles)
        return _save(fig, out_stem)


# --------------------------------------------------------------------------- Figure 6


def fig6_kde(
    positions: pd.DataFrame,
    out_stem: str | Path,
    rng: np.random.Generator,
    sizes: Sequence[int] = (15, 20, 25, 29),
    geometry: Mapping[str, Mapping[str, Any]] | None = None,
    max_points: int = 4000,
    variant: str = PAPER_VARIANT,
    style: str | Path | None = None,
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
        geometry: :func:`geometry_from_config` output (default: paper geometry).
        max_points: Points per panel fed to the KDE.
        variant: Variant to plot.
        style: Matplotlib style file.

    Returns:
        The written paths.

    """
    import seaborn as sns

    geo = geometry or geometry_from_config(None)
    df = positions if _empty(positions) else positions[positions["variant"] == variant]
    sizes = list(sizes)
    with _style(style):
        fig, axes = plt.subplots(len(sizes), 2, figsize=(5.2, 2.5 * len(sizes)), squeeze=False)
        for r, n in enumerate(sizes):
            for c, task in enumerate(TASKS):
                ax = axes[r, c]
                sub = None if _empty(df) else df[(df["task"] == task) & (df["n_agents"] == n)]
                if _empty(sub) or len(sub) < 3:
                    _note(ax, f"N={n}: no positions for {task}")
                    continue
                if len(sub) > max_points:
                    sub = sub.iloc[np.sort(rng.choice(len(sub), max_points, replace=False))]
                try:
                    sns.kdeplot(x=sub["x"].astype(float), y=sub["y"].astype(float), fill=True,
                                ax=ax, cmap="viridis", thresh=0.02, levels=10)
                except (ValueError, np.linalg.LinAlgError) as exc:
                    _note(ax, f"N={n}: KDE failed ({exc})")
                    continue
                _draw_geometry(ax, geo.get(task, DEFAULT_GEOMETRY["go_to_position"]))
                _arena(ax, df[df["task"] == task])
                ax.set_title(f"{TASK_LABELS[task]}, N={n}")
                ax.set_xlabel("x (m)")
                ax.set_ylabel("y (m)")
        fig.tight_layout()
        return _save(fig, out_stem)


# --------------------------------------------------------------------------- Figure 7


def fig7_trajectories(
    positions: pd.DataFrame,
    out_stem: str | Path,
    sizes: Sequence[int] = (15, 20, 26, 29),
    geometry: Mapping[str, Mapping[str, Any]] | None = None,
    task: str = "obstacle_avoidance",
    variant: str = PAPER_VARIANT,
    style: str | Path | None = None,
) -> list[Path]:
    """positions: agent positions per step; Figure 7, one episode's trajectories per N.

    For each size the first recorded (seed, episode) in sort order is drawn,
    one colour per agent, star = goal, red circle and cross = obstacle.

    Args:
        positions: Positions table.
        out_stem: Output path without suffix.
        sizes: Swarm sizes, one panel each.
        geometry: :func:`geometry_from_config` output.
        task: Task to draw.
        variant: Variant to draw.
        style: Matplotlib style file.

    Returns:
        The written paths.

    """
    geo = (geometry or geometry_from_config(None)).get(task, DEFAULT_GEOMETRY[task])
    df = positions if _empty(positions) else positions[
        (positions["variant"] == variant) & (positions["task"] == task)]
    sizes = list(sizes)
    with _style(style):
        fig, axes = plt.subplots(1, len(sizes), figsize=(2.6 * len(sizes), 2.9), squeeze=False)
        for ax, n in zip(axes[0], sizes, strict=True):
            sub = None if _empty(df) else df[df["n_agents"] == n]
            if _empty(sub):
                _note(ax, f"N={n}: no recorded episode")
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
            _draw_geometry(ax, geo)
            _arena(ax, df)
            ax.set_title(f"N={n} (seed {seed}, episode {episode})")
            ax.set_xlabel("x (m)")
        axes[0, 0].set_ylabel("y (m)")
        fig.tight_layout()
        return _save(fig, out_stem)


# --------------------------------------------------------------------------- zero-shot / ablation


def _iqm_curve(df: pd.DataFrame, metric: str, rng: np.random.Generator, n_boot: int):
    rows = []
    for n, g in df.groupby("n_agents"):
        mat = stats.seed_episode_matrix(g, metric)
        if np.isfinite(mat).any():
            rows.append((n, *stats.iqm_bootstrap_ci(mat, rng, n_boot)))
    return pd.DataFrame(rows, columns=["n_agents", "iqm", "lo", "hi"])


FIXED_COLORS = {PAPER_VARIANT: "#0072B2", "greedy": "black", "random": "0.55"}
"""Colours that mean the same variant in every figure."""


def variant_colors(variants: Iterable[str]) -> dict[str, Any]:
    """One colour per variant, none repeated within a figure.

    ``dgql``, ``greedy`` and ``random`` keep :data:`FIXED_COLORS`; the other
    variants take, in order, the remaining colour-blind-safe colours of the
    committed style's cycle, then tab20.
    """
    cycle = [c["color"] for c in plt.rcParams["axes.prop_cycle"]] or []
    fixed = {matplotlib.colors.to_hex(c) for c in FIXED_COLORS.values()}
    free = [c for c in cycle if matplotlib.colors.to_hex(c) not in fixed]
    free += [matplotlib.colors.to_hex(c) for c in plt.get_cmap("tab20").colors]
    out: dict[str, Any] = {}
    for v in dict.fromkeys(variants):
        if v in FIXED_COLORS:
            out[v] = FIXED_COLORS[v]
        else:
            out[v] = free[len([k for k in out if k not in FIXED_COLORS]) % len(free)]
    return out


def packing_floor_curve(sizes: Sequence[int], agent_radius: float) -> np.ndarray:
    """sizes: (n_sizes,) -> (n_sizes,) :func:`swarmscale.analysis.packing.packing_floor` at each N."""
    from swarmscale.analysis.packing import packing_floor

    return np.array([packing_floor(int(n), agent_radius) for n in sizes])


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
        if _empty(sub) or metric not in sub:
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


def _zero_shot_panels(
    fig, specs, df: pd.DataFrame, tasks: Sequence[str], variants: Sequence[str], metric: str,
    rng: np.random.Generator, n_boot: int, n_train: int, agent_radius: float | None,
    title: str,
) -> dict[str, Any]:
    """Draw one zero-shot panel per task; return the legend handles by label."""
    colors = variant_colors(variants)
    handles: dict[str, Any] = {}
    for spec, task in zip(specs, tasks, strict=True):
        sub = df[df["task"] == task] if not _empty(df) else df
        curves = {} if _empty(sub) else _curves(sub, variants, metric, rng, n_boot)
        off = [v for v in curves if v == "random"]
        top, ax = _zero_shot_axes(fig, spec, bool(off) and len(curves) > len(off))
        if not curves:
            _note(ax, f"no {metric} for {task}")
            continue
        for v, (curve, n_seeds) in curves.items():
            target = top if (top is not None and v in off) else ax
            label = f"{v} ({_plural(n_seeds, 'seed')})"
            _draw_curve(target, curve, colors[v], label, dashed=v in BASELINES)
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


def _legend_below(fig, handles: Mapping[str, Any]) -> None:
    if handles:
        fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                   ncol=min(len(handles), 4), frameon=False)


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
    style: str | Path | None = None,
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
        n_train: Training swarm size (default: the ``n_train`` column, else 10).
        metric: Column to plot.
        variants: Variants in plotting order (default: dgql, greedy, random as present).
        agent_radius: Agent disc radius in metres for the packing floor (None: no floor).
        style: Matplotlib style file.

    Returns:
        The written paths.

    """
    tasks = _tasks(eval_df)
    with _style(style):
        fig = plt.figure(figsize=(4.4 * len(tasks), 3.8), layout="constrained")
        specs = list(fig.add_gridspec(1, len(tasks)))
        if _empty(eval_df):
            for spec in specs:
                _note(fig.add_subplot(spec), "no evaluation rows")
            return _save(fig, out_stem)
        nt = n_train or _n_train(eval_df)
        order = list(variants) if variants is not None else _main_and_baselines(eval_df)
        handles = _zero_shot_panels(fig, specs, eval_df, tasks, order, metric, rng, n_boot, nt,
                                    agent_radius, "zero-shot scaling")
        _legend_below(fig, handles)
        return _save(fig, out_stem)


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
    style: str | Path | None = None,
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
        n_train: Training swarm size.
        metric: Column to plot.
        base: Reference variant drawn in every panel.
        agent_radius: Agent disc radius in metres for the packing floor (None: no floor).
        style: Matplotlib style file.

    Returns:
        The written paths.

    """
    groups = dict(group_variants) or {"(no ablation groups)": []}
    tasks = _tasks(eval_df)
    with _style(style):
        fig = plt.figure(figsize=(4.4 * len(tasks), 3.3 * len(groups)), layout="constrained")
        grid = fig.add_gridspec(len(groups), len(tasks))
        nt = n_train or (10 if _empty(eval_df) else _n_train(eval_df))
        handles: dict[str, Any] = {}
        for r, (group, variants) in enumerate(groups.items()):
            wanted = [base, *[v for v in variants if v != base]]
            present = [] if _empty(eval_df) else _ordered_variants(eval_df, wanted)
            if _empty(eval_df) or not present:
                for c in range(len(tasks)):
                    _note(fig.add_subplot(grid[r, c]),
                          f"{group}: no data for {', '.join(wanted) or 'any variant'}")
                continue
            missing = [v for v in wanted if v not in present]
            shown = present + (["greedy"] if "greedy" in set(eval_df["variant"]) else [])
            title = group + (f" (missing: {', '.join(missing)})" if missing else "")
            handles.update(_zero_shot_panels(
                fig, [grid[r, c] for c in range(len(tasks))], eval_df, tasks, shown, metric,
                rng, n_boot, nt, agent_radius, title))
        _legend_below(fig, handles)
        return _save(fig, out_stem)


def _ordered_variants(df: pd.DataFrame, variants: Iterable[str] | None) -> list[str]:
    present = list(dict.fromkeys(df["variant"]))
    if variants is not None:
        return [v for v in variants if v in present]
    first = [v for v in (PAPER_VARIANT, *BASELINES) if v in present]
    return first + sorted(v for v in present if v not in first)


# --------------------------------------------------------------------------- dispatch

FIGURES = {
    "fig1_cost": fig1_cost,
    "fig4_training": fig4_training,
    "fig5_scaling": fig5_scaling_boxplots,
    "fig6_kde": fig6_kde,
    "fig7_trajectories": fig7_trajectories,
    "fig_zero_shot": fig_zero_shot,
    "fig_ablation": fig_ablation,
}
"""Figure name (the output file stem) -> function."""


def render(
    name: str,
    tables: Mapping[str, pd.DataFrame],
    out_stem: str | Path,
    config: Mapping[str, Any] | None = None,
) -> list[Path]:
    """Render figure ``name`` from ``tables`` with the settings in ``config["report"]``.

    Args:
        name: A key of :data:`FIGURES`.
        tables: ``{"train"|"eval"|"positions"|"bench": DataFrame}``; only the
            figure's own table is needed.
        out_stem: Output path without suffix.
        config: Run config; uses ``report.seed``, ``report.n_boot``,
            ``report.kde_sizes``, ``report.trajectory_sizes``, ``tasks`` and
            ``ablations.groups`` (restricted to ``ablations.run`` when given).

    Returns:
        The written paths.

    Raises:
        KeyError: For an unknown figure name.

    """
    if name not in FIGURES:
        raise KeyError(f"figure {name!r}: unknown; known: {sorted(FIGURES)}")
    config = config or {}
    rep = config.get("report") or {}
    seed, n_boot = int(rep.get("seed", 0)), int(rep.get("n_boot", 1000))
    rng = np.random.default_rng(np.random.SeedSequence([seed, sum(map(ord, name))]))
    geo = geometry_from_config(config)
    radius = (config.get("env") or {}).get("agent_radius")
    if name == "fig1_cost":
        return fig1_cost(tables.get("bench"), out_stem)
    if name == "fig4_training":
        return fig4_training(tables.get("train"), out_stem, rng, n_boot)
    if name == "fig5_scaling":
        return fig5_scaling_boxplots(tables.get("eval"), out_stem, agent_radius=radius)
    if name == "fig6_kde":
        return fig6_kde(tables.get("positions"), out_stem, rng,
                        rep.get("kde_sizes", (15, 20, 25, 29)), geo)
    if name == "fig7_trajectories":
        return fig7_trajectories(tables.get("positions"), out_stem,
                                 rep.get("trajectory_sizes", (15, 20, 26, 29)), geo)
    if name == "fig_zero_shot":
        study = config.get("study") or {}
        main = [*study.get("variants", [PAPER_VARIANT]), *study.get("baselines", BASELINES)]
        ev = tables.get("eval")
        present = set() if _empty(ev) else set(ev["variant"])
        order = [v for v in dict.fromkeys(main) if v in present] or None
        return fig_zero_shot(ev, out_stem, rng, n_boot, variants=order, agent_radius=radius)
    abl = config.get("ablations") or {}
    groups = abl.get("groups") or {}
    if abl.get("run") is not None:
        groups = {g: groups[g] for g in abl["run"] if g in groups}
    return fig_ablation(tables.get("eval"), groups, out_stem, rng, n_boot, agent_radius=radius)
