"""What every figure shares: the committed style, saving, notes, colours, geometry.

Each figure module draws with :func:`style` and writes with :func:`save`:
``<stem>.pdf`` and ``<stem>.png``, backend Agg, no creation date in the PDF,
so the same data give the same files. A size, task or variant missing from
the data leaves its panel with a :func:`note` instead of failing.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from swarmscale.config import BASELINES, StudyConfig  # noqa: E402

logger = logging.getLogger(__name__)

STYLE = Path(str(resources.files("swarmscale.analysis.figures") / "swarmscale.mplstyle"))
"""The committed matplotlib style, shipped inside the package."""
TASK_LABELS = {"go_to_position": "Go to Position", "obstacle_avoidance": "Obstacle Avoidance"}
"""Panel titles of the tasks."""
PAPER_VARIANT = "dgql"
"""The paper policy: its colour is fixed in every figure."""
FIXED_COLORS = {PAPER_VARIANT: "#0072B2", "greedy": "black", "random": "0.55"}
"""Colours that mean the same variant in every figure."""


def style(path: str | Path | None = None) -> Any:
    """Context manager of the matplotlib style ``path`` (default: :data:`STYLE`)."""
    path = Path(path) if path is not None else STYLE
    if path.is_file():
        return plt.style.context(str(path))
    logger.warning("matplotlib style %s not found; using matplotlib defaults", path)
    return plt.style.context("default")


def save(fig: plt.Figure, out_stem: str | Path) -> list[Path]:
    """Write ``fig`` to ``<out_stem>.pdf`` and ``.png`` without dates; close it; the paths."""
    stem = Path(out_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_name(stem.name + ".pdf"), stem.with_name(stem.name + ".png")]
    fig.savefig(paths[0], metadata={"CreationDate": None, "Producer": None})
    fig.savefig(paths[1], metadata={"Software": None})
    plt.close(fig)
    logger.info("wrote %s", ", ".join(map(str, paths)))
    return paths


def note(ax: plt.Axes, text: str) -> None:
    """Replace a panel's content by a grey note (what is missing)."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=8,
            color="0.4", wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)


def tasks_of(df: pd.DataFrame | None, tasks: Sequence[str] | None = None) -> list[str]:
    """The panels' tasks: ``tasks`` when given, else those in the data (sorted)."""
    if tasks is not None:
        return list(tasks)
    present = [] if df is None or "task" not in df else sorted(df["task"].unique())
    return present or list(TASK_LABELS)


def empty(df: pd.DataFrame | None) -> bool:
    """Whether a table is missing or has no rows."""
    return df is None or len(df) == 0


def plural(n: int, word: str) -> str:
    """``"1 seed"``, ``"2 seeds"``."""
    return f"{n} {word}" + ("" if n == 1 else "s")


def select_variant(df: pd.DataFrame | None, variant: str) -> pd.DataFrame | None:
    """The rows of one variant (the table itself when it has no ``variant`` column)."""
    if df is None or "variant" not in df:
        return df
    return df[df["variant"] == variant]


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


def is_baseline(variant: str) -> bool:
    """Whether ``variant`` is a non-learned baseline (drawn dashed)."""
    return variant in BASELINES


def ordered_variants(df: pd.DataFrame, variants: Iterable[str] | None) -> list[str]:
    """``variants`` that are in the data, in order; default: paper policy, baselines, the rest."""
    present = list(dict.fromkeys(df["variant"]))
    if variants is not None:
        return [v for v in variants if v in present]
    first = [v for v in (PAPER_VARIANT, *BASELINES) if v in present]
    return first + sorted(v for v in present if v not in first)


def packing_floor_curve(sizes: Sequence[int], agent_radius: float) -> np.ndarray:
    """sizes: (n_sizes,) -> (n_sizes,) :func:`~swarmscale.analysis.packing.packing_floor` per N."""
    from swarmscale.analysis.packing import packing_floor

    return np.array([packing_floor(int(n), agent_radius) for n in sizes])


def legend_below(fig: plt.Figure, handles: Mapping[str, Any]) -> None:
    """One figure legend below the panels (nothing when there are no handles)."""
    if handles:
        fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                   ncol=min(len(handles), 4), frameon=False)


# --------------------------------------------------------------------------- the arena


def geometry(study: StudyConfig) -> dict[str, dict[str, Any]]:
    """Goal and obstacle of each task of the study, for :func:`draw_geometry`.

    Returns:
        ``{task: {"goal": (x, y), "obstacle_center": (x, y) | None,
        "obstacle_radius": float | None}}``.

    """
    out = {}
    for name, task in study.task_configs.items():
        centre = task.obstacle_center
        out[name] = {"goal": tuple(task.goal),
                     "obstacle_center": None if centre is None else tuple(centre),
                     "obstacle_radius": None if centre is None else float(task.obstacle_radius)}
    return out


def draw_geometry(ax: plt.Axes, geo: Mapping[str, Any] | None) -> None:
    """Goal (star) and obstacle (red disc and cross) of one task; nothing when ``geo`` is None."""
    if geo is None:
        return
    gx, gy = geo["goal"]
    ax.plot([gx], [gy], marker="*", markersize=12, color="black", linestyle="none",
            label="goal", zorder=5)
    if geo.get("obstacle_center") is not None:
        ox, oy = geo["obstacle_center"]
        r = geo["obstacle_radius"]
        ax.add_patch(Circle((ox, oy), r, facecolor="red", alpha=0.25, edgecolor="red", zorder=4))
        ax.plot([ox], [oy], marker="x", markersize=8, color="red", linestyle="none",
                label="obstacle", zorder=5)


def arena(ax: plt.Axes, xy: pd.DataFrame | None = None) -> None:
    """Square limits: the 2 x 2 m arena, widened if agents leave it (VMAS has no walls)."""
    lim = 1.0
    if xy is not None and len(xy):
        lim = max(lim, 1.05 * float(np.nanquantile(np.abs(xy[["x", "y"]].to_numpy(float)),
                                                   0.995)))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")


# --------------------------------------------------------------------------- caption facts


def count(df: pd.DataFrame | None, col: str) -> int:
    """Distinct values of ``col`` (0 when the table or column is missing)."""
    return 0 if df is None or col not in df else int(df[col].nunique())


def episodes_per_cell(df: pd.DataFrame, keys: list[str]) -> str:
    """Episodes per ``keys`` cell: ``"6"`` or a range ``"4-6"``."""
    if len(df) == 0:
        return "0"
    per = df.groupby(keys)["episode"].nunique()
    lo, hi = int(per.min()), int(per.max())
    return str(lo) if lo == hi else f"{lo}-{hi}"


def sizes_text(df: pd.DataFrame | None) -> str:
    """The swarm sizes in a table, comma-separated (``"none"`` when empty)."""
    if df is None or "n_agents" not in df or len(df) == 0:
        return "none"
    return ", ".join(str(int(n)) for n in sorted(df["n_agents"].unique()))


# --------------------------------------------------------------------------- settings


@dataclass(frozen=True)
class Settings:
    """What a figure's ``plot()`` reads from the study besides its tables.

    Attributes:
        rng: Generator of the figure's bootstrap and subsamples (seeded per figure).
        n_boot: Bootstrap replicates.
        variant: The main variant the single-policy figures draw.
        variants: Main variants then baselines, in plotting order.
        tasks: The study's tasks (one panel column each).
        kde_sizes: Swarm sizes of the KDE figure.
        trajectory_sizes: Swarm sizes of the trajectory figure.
        geometry: :func:`geometry` of the study's tasks.
        agent_radius: Agent disc radius in metres (the packing floor).
        groups: Enabled ablation groups -> their variants.

    """

    rng: np.random.Generator
    n_boot: int
    variant: str
    variants: tuple[str, ...]
    tasks: tuple[str, ...]
    kde_sizes: tuple[int, ...]
    trajectory_sizes: tuple[int, ...]
    geometry: Mapping[str, Mapping[str, Any]]
    agent_radius: float
    groups: Mapping[str, tuple[str, ...]]

    @classmethod
    def from_study(cls, study: StudyConfig, rng: np.random.Generator) -> Settings:
        """Settings of a study (its :class:`~swarmscale.config.ReportConfig` and tasks)."""
        report = study.report
        return cls(
            rng=rng, n_boot=int(report.n_boot), variant=study.variants[0],
            variants=(*study.variants, *study.baselines), tasks=tuple(study.tasks),
            kde_sizes=tuple(report.kde_sizes), trajectory_sizes=tuple(report.trajectory_sizes),
            geometry=geometry(study),
            agent_radius=float(study.task_configs[study.tasks[0]].agent_radius),
            groups=dict(study.ablation_groups))
