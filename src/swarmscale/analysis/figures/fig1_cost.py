"""Figure 1: inference time against N, d and k, with the fitted theory ``a K (N d^2 + E d) + b``."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from swarmscale.analysis.claim_tests import fmt
from swarmscale.analysis.figures._base import empty, note, save, sizes_text, style

FIGURE = {"tables": ("bench",), "category": "Cost", "order": 10}
"""Registry entry (read from the source by :mod:`.registry`, no import): input tables, report
category, position in the report."""

__all__ = ["SWEEP_CODES", "fit_cost", "fig1_cost", "plot", "facts"]

SWEEPS = (("n_agents", "swarm size N"), ("hidden", "hidden width d"), ("k", "neighbours k"))
"""The swept parameter of each panel and its axis label."""
SWEEP_CODES = {"n_agents": "n", "hidden": "d", "k": "k"}
"""``bench.parquet`` ``sweep`` label of each swept parameter."""


def _keys(bench: pd.DataFrame) -> list[str]:
    return [c for c in ("path", "method", "device") if c in bench.columns]


def fit_cost(bench: pd.DataFrame) -> pd.DataFrame:
    """bench: rows of the cost table; least-squares ``median_s = a * theory_cost + b`` per group.

    Args:
        bench: Needs ``path``, ``median_s``, ``theory_cost`` (``method`` and
            ``device`` optional; each combination is fitted on its own).

    Returns:
        One row per (path, method, device) with ``fit_a``, ``fit_b``, ``fit_r2``.

    """
    keys = _keys(bench)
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


def _sweep_rows(bench: pd.DataFrame, col: str, ref: Mapping[str, Any]) -> pd.DataFrame:
    """The rows of the sweep over ``col``: by ``sweep`` label, else the others at reference."""
    if "sweep" in bench.columns:  # one-factor-at-a-time grid labels its rows
        return bench[bench["sweep"] == SWEEP_CODES[col]]
    mask = np.ones(len(bench), bool)
    for other in (*[o for o, _ in SWEEPS if o != col], "layers"):
        if other in bench.columns:
            mask &= (bench[other] == bench[other].mode().iloc[0]
                     if other not in ref else bench[other] == ref[other]).to_numpy()
    return bench[mask]


def _fit_line(fits: pd.DataFrame, keys: list[str], key: tuple) -> tuple[float, float] | None:
    """``(a, b)`` of one (path, method, device) group, or None without a finite fit."""
    f = fits
    for k, v in zip(keys, key, strict=True):
        f = f[f[k] == v]
    if len(f) and np.isfinite(f["fit_a"].iloc[0]):
        return float(f["fit_a"].iloc[0]), float(f["fit_b"].iloc[0])
    return None


def _panel(ax: plt.Axes, sub: pd.DataFrame, col: str, label: str, keys: list[str],
           fits: pd.DataFrame) -> None:
    for i, (key, g) in enumerate(sub.groupby(keys)):
        key = key if isinstance(key, tuple) else (key,)
        agg = {"median_s": ("median_s", "median")}
        for extra in ("iqr_s", "theory_cost"):
            if extra in g:
                agg[extra] = (extra, "median")
        g = g.groupby(col, as_index=False).agg(**agg).sort_values(col)
        color = f"C{i}"
        yerr = g["iqr_s"] / 2 * 1e3 if "iqr_s" in g else None
        ax.errorbar(g[col], g["median_s"] * 1e3, yerr=yerr, fmt="o", color=color,
                    label=" / ".join(map(str, key)))
        line = _fit_line(fits, keys, key) if "theory_cost" in g else None
        if line is not None:
            a, b = line
            ax.plot(g[col], (a * g["theory_cost"] + b) * 1e3, "-", color=color)
    if sub[col].max() / max(sub[col].min(), 1e-12) > 30:
        ax.set_xscale("log")
    t = sub["median_s"][sub["median_s"] > 0]
    if len(t) and t.max() / t.min() > 30:
        ax.set_yscale("log")
    ax.set_xlabel(label)
    ax.set_ylabel("forward time (ms)")
    fixed = ", ".join(f"{o}={sub[o].mode().iloc[0]}" for o, _ in SWEEPS if o != col and o in sub)
    ax.set_title(f"vs {label} ({fixed})")


def fig1_cost(
    bench: pd.DataFrame,
    out_stem: str | Path,
    fits: pd.DataFrame | None = None,
    reference: Mapping[str, int] | None = None,
    style_path: str | Path | None = None,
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
        style_path: Matplotlib style file (default: the committed one).

    Returns:
        The written paths.

    """
    with style(style_path):
        fig, axes = plt.subplots(1, 3, figsize=(9, 3))
        if empty(bench):
            for ax in axes:
                note(ax, "no benchmark rows")
            return save(fig, out_stem)
        keys = _keys(bench)
        if fits is None:
            if {"fit_a", "fit_b"} <= set(bench.columns):
                fits = bench.groupby(keys)[["fit_a", "fit_b"] + (
                    ["fit_r2"] if "fit_r2" in bench.columns else [])].first().reset_index()
            else:
                fits = fit_cost(bench)
        ref = {c: bench[c].mode().iloc[0] for c, _ in SWEEPS if c in bench.columns}
        ref.update(reference or {})
        for ax, (col, label) in zip(axes, SWEEPS, strict=True):
            if col not in bench.columns:
                note(ax, f"column {col} missing")
                continue
            sub = _sweep_rows(bench, col, ref)
            if sub[col].nunique() < 2:
                note(ax, f"no sweep over {col}")
                continue
            _panel(ax, sub, col, label, keys, fits)
        handles, labels = axes[0].get_legend_handles_labels()
        if handles:
            fig.legend(handles, labels, loc="lower center", ncol=min(5, len(handles)),
                       bbox_to_anchor=(0.5, 0.0))
        fig.suptitle("Inference cost: markers measured (median, IQR), lines fitted "
                     "a K(N d^2 + E d) + b")
        fig.tight_layout(rect=(0, 0.1 if handles else 0, 1, 1))
        return save(fig, out_stem)


def plot(tables: Mapping[str, pd.DataFrame], out_stem: str | Path, settings: Any) -> list[Path]:
    """Draw the figure from the ``bench`` table (``settings`` unused)."""
    return fig1_cost(tables.get("bench"), out_stem)


def facts(tables: Mapping[str, pd.DataFrame | None], variant: str) -> list[str]:
    """Caption sentences: the benchmark grid and the fit's R^2 per group."""
    b = tables.get("bench")
    if b is None or len(b) == 0:
        return ["No cost benchmark rows."]
    fits = []
    if "fit_r2" in b:
        for key, g in b.groupby(_keys(b)):
            key = key if isinstance(key, tuple) else (key,)
            r2 = fmt(g["fit_r2"].iloc[0], missing="")
            fits.append(f"{' / '.join(map(str, key))}: R^2 = {r2}")
    return [
        f"Median forward-pass time of {len(b)} benchmark configurations "
        f"(N = {sizes_text(b)}; d = {', '.join(map(str, sorted(b['hidden'].unique())))}; "
        f"k = {', '.join(map(str, sorted(b['k'].unique())))}) against the fitted "
        f"theory a K (N d^2 + E d) + b. "
        + ("Fit: " + "; ".join(fits) + "." if fits else "")
    ]
