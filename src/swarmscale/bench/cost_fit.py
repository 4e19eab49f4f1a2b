"""Fits and summaries of a cost table (:mod:`swarmscale.bench.cost`, Fig. 1).

Section 4.3 predicts that one forward pass costs ``K (|V| d^2 + |E| d)`` up to
a constant. :func:`add_fit` stores the one-constant fit ``median_s = a
theory_cost + b`` per (path, method, device) in the table; :func:`summarise`
adds the diagnostics that separate the terms: per-axis R^2, local scaling
exponents (:func:`axis_exponents`), a two-constant fit (:func:`fit_two_terms`),
per-agent flatness of the decentralised step and throughputs. Every function
here reads a table only; nothing is timed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

__all__ = [
    "AXIS_COLUMN", "TIME_COLUMNS", "Fit", "add_fit", "axis_exponents", "fit_linear",
    "fit_two_terms", "format_summary", "full_summary", "per_agent_ratio", "summarise",
]

@dataclass(frozen=True)
class Fit:
    """Least-squares fit ``y = a x + b``."""

    a: float
    """Slope."""
    b: float
    """Intercept."""
    r2: float
    """Coefficient of determination."""


def fit_linear(x: Sequence[float], y: Sequence[float]) -> Fit:
    """Ordinary least squares ``y = a x + b`` (numpy ``lstsq``) and its R^2.

    Shapes:
        x: (n,); y: (n,) with n >= 2
    """
    xa = np.asarray(x, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    if xa.shape != ya.shape or xa.ndim != 1 or xa.size < 2:
        raise ValueError(f"fit_linear: need two equal 1-d arrays of >= 2 values, got {xa.shape}")
    design = np.stack([xa, np.ones_like(xa)], axis=1)
    (a, b), *_ = np.linalg.lstsq(design, ya, rcond=None)
    ss_res = float(np.sum((ya - (a * xa + b)) ** 2))
    ss_tot = float(np.sum((ya - ya.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else (1.0 if ss_res == 0 else 0.0)
    return Fit(float(a), float(b), float(r2))




def add_fit(df: pd.DataFrame) -> pd.DataFrame:
    """Add the theory fit ``median_s = a theory_cost + b`` per (path, method, device).

    Each configuration enters the fit once (rows repeated across sweeps share it).
    Adds ``fit_a``, ``fit_b``, ``fit_r2``, ``residual`` and ``residual_rel``.
    """
    df = df.copy()
    for col in ("fit_a", "fit_b", "fit_r2", "residual", "residual_rel"):
        df[col] = np.nan
    keys = ["n_agents", "hidden", "k", "layers"]
    for _, group in df.groupby(["path", "method", "device"], sort=False):
        unique = group.drop_duplicates(keys)
        if len(unique) < 2:
            continue
        fit = fit_linear(unique["theory_cost"], unique["median_s"])
        pred = fit.a * group["theory_cost"] + fit.b
        df.loc[group.index, "fit_a"] = fit.a
        df.loc[group.index, "fit_b"] = fit.b
        df.loc[group.index, "fit_r2"] = fit.r2
        df.loc[group.index, "residual"] = group["median_s"] - pred
        df.loc[group.index, "residual_rel"] = (group["median_s"] - pred) / group["median_s"]
    for col in ("messages_counted", "bytes_counted"):
        df[col] = df[col].astype("Int64")
    return df


TIME_COLUMNS = {"median_s": "wall clock, median", "cpu_median_s": "thread CPU time, median",
                "min_s": "wall clock, fastest block"}
"""Time columns a summary can be computed on, and their names."""


def per_agent_ratio(df: pd.DataFrame, method: str, device: str = "cpu", n_max: int = 10000,
                    time_col: str = "median_s") -> float:
    """max/min of the per-agent time over the n sweep with N <= ``n_max`` for one method."""
    rows = df[(df.sweep == "n") & (df.method == method) & (df.device == device)
              & (df.n_agents <= n_max)]
    per_agent = rows[time_col] / rows.agents_timed
    if len(rows) < 2 or not per_agent.notna().all():
        return float("nan")
    return float(per_agent.max() / per_agent.min())


def fit_two_terms(df: pd.DataFrame, time_col: str = "median_s") -> dict[str, float]:
    """Diagnostic fit ``t = a_v K|V|d^2 + a_e K|E|d + b``: one constant per term.

    Section 4.3's single constant assumes a dense multiply-add (``|V| d^2``) costs
    the same as a gathered/scattered one (``|E| d``); this fit shows how far apart
    the two are on the machine. Each configuration enters once.
    """
    rows = df.drop_duplicates(["n_agents", "hidden", "k", "layers"])
    y = rows[time_col].to_numpy(np.float64)
    dense = (rows.layers * rows.agents_timed * rows.hidden**2).to_numpy(np.float64)
    sparse = (rows.layers * rows.n_edges * rows.hidden).to_numpy(np.float64)
    design = np.stack([dense, sparse, np.ones_like(y)], axis=1)
    if len(y) < 3 or not np.isfinite(y).all():
        return {"a_v": float("nan"), "a_e": float("nan"), "b": float("nan"), "r2": float("nan")}
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum((y - design @ coef) ** 2)) / ss_tot if ss_tot > 0 else 1.0
    return {"a_v": float(coef[0]), "a_e": float(coef[1]), "b": float(coef[2]), "r2": r2}


AXIS_COLUMN = {"n": "n_agents", "d": "hidden", "k": "k", "K": "layers"}
"""The grid column each sweep varies (the sweeps of :data:`swarmscale.bench.cost.SWEEPS`)."""


def axis_exponents(df: pd.DataFrame, time_col: str = "median_s") -> dict[str, dict[str, float]]:
    """Local scaling exponents per axis: measured vs Section 4.3's theory.

    For each sweep, the slope of log(time) and of log(theory_cost) against
    log(axis value) over the upper half of the sweep's values (at least two),
    where fixed per-call costs matter least. Theory: N -> 1, k -> < 1 (the
    |V| d^2 term does not grow with k), d -> up to 2, K -> 1.
    """
    out = {}
    for sweep, col in AXIS_COLUMN.items():
        rows = df[df.sweep == sweep].sort_values(col)
        values = np.sort(rows[col].unique())
        if len(values) < 2:
            continue
        upper = values[min(len(values) // 2, len(values) - 2):]
        top = rows[rows[col].isin(upper)]
        x = np.log(top[col].to_numpy(np.float64))
        out[sweep] = {
            "measured": fit_linear(x, np.log(top[time_col].to_numpy(np.float64))).a,
            "theory": fit_linear(x, np.log(top.theory_cost.to_numpy(np.float64))).a,
            "from": float(upper[0]), "to": float(upper[-1]),
        }
    return out


def summarise(df: pd.DataFrame, device: str = "cpu", time_col: str = "median_s"
              ) -> dict[str, Any]:
    """Compute the headline figures of a cost table (one device, one clock).

    Args:
        df: A cost table (:data:`swarmscale.bench.cost.COLUMNS`).
        device: Rows of this device.
        time_col: ``median_s`` (wall clock, the stored fit), ``cpu_median_s`` or
            ``min_s`` (see :data:`TIME_COLUMNS`).

    Returns:
        A dict: ``fit`` (theory fit R^2, a, b per method), ``fit_two_terms``,
        ``r2_time_vs_n`` (centralised time vs N, linear fit on the n sweep),
        ``exponent_n`` (slope of log time vs log N for N >= the base N),
        ``exponents`` (:func:`axis_exponents`),
        ``sweep_r2`` (per axis: R^2 of the centralised time vs theory_cost within
        the sweep), ``sweep_max_rel_residual`` (largest |relative residual| of the
        global fit on the axis), ``per_agent_ratio`` (per decentralised method,
        N <= 10 000), ``per_agent_s`` (ego and swarm per-agent time by N),
        ``swarm_marginal`` (swarm call time = per_call + N per_agent), the
        throughputs (agents/s) and the acceptance flags.

    """
    d = df[(df.device == device) & df[time_col].notna()]
    out: dict[str, Any] = {"device": device, "clock": TIME_COLUMNS[time_col], "fit": {},
                           "per_agent_ratio": {}, "per_agent_s": {}}
    for method, group in d.groupby("method", sort=False):
        unique = group.drop_duplicates(["n_agents", "hidden", "k", "layers"])
        if len(unique) >= 2:
            fit = fit_linear(unique.theory_cost, unique[time_col])
            out["fit"][method] = {"r2": fit.r2, "a": fit.a, "b": fit.b}
    cen = d[d.method == "batched"]
    out["fit_two_terms"] = fit_two_terms(cen, time_col)
    nsw = cen[cen.sweep == "n"].sort_values("n_agents")
    out["r2_time_vs_n"] = (fit_linear(nsw.n_agents, nsw[time_col]).r2 if len(nsw) >= 2
                           else float("nan"))
    n0 = int(d[d.sweep == "d"].n_agents.iloc[0]) if (d.sweep == "d").any() else None
    out["base_n_agents"] = n0
    big = nsw[nsw.n_agents >= (n0 or 0)]
    out["exponent_n"] = (fit_linear(np.log(big.n_agents), np.log(big[time_col])).a
                         if len(big) >= 2 else float("nan"))
    out["exponents"] = axis_exponents(cen, time_col)
    pred = {m: f["a"] * d.theory_cost + f["b"] for m, f in out["fit"].items()}
    out["sweep_r2"], out["sweep_max_rel_residual"] = {}, {}
    for sweep in AXIS_COLUMN:
        rows = cen[cen.sweep == sweep]
        if len(rows) >= 2 and rows.theory_cost.nunique() >= 2 and "batched" in pred:
            out["sweep_r2"][sweep] = fit_linear(rows.theory_cost, rows[time_col]).r2
            rel = (rows[time_col] - pred["batched"][rows.index]) / rows[time_col]
            out["sweep_max_rel_residual"][sweep] = float(rel.abs().max())
    for method in ("ego", "ego_batch", "swarm", "act"):
        out["per_agent_ratio"][method] = per_agent_ratio(d, method, device, time_col=time_col)
        rows = d[(d.method == method) & (d.sweep == "n")]
        out["per_agent_s"][method] = {
            int(n): float(t / a) for n, t, a in zip(rows.n_agents, rows[time_col],
                                                   rows.agents_timed, strict=True)
        }
    swarm = d[(d.method == "swarm") & (d.sweep == "n")]
    if len(swarm) >= 2:
        fit = fit_linear(swarm.n_agents, swarm[time_col])
        out["swarm_marginal"] = {"per_agent_s": fit.a, "per_call_s": fit.b, "r2": fit.r2}
    base = cen[cen.n_agents == n0] if n0 is not None else cen.iloc[:0]
    out["throughput"] = {
        "centralised_base_agents_per_s": float(n0 / base[time_col].iloc[0]) if len(base) else None,
        "centralised_max_agents_per_s": float((nsw.n_agents / nsw[time_col]).max())
        if len(nsw) else None,
    }
    for method in ("swarm", "ego", "ego_batch"):
        rows = d[(d.method == method) & (d.sweep == "n") & (d.n_agents == n0)]
        if len(rows):
            per_agent = rows[time_col].iloc[0] / rows.agents_timed.iloc[0]
            out["throughput"][f"{method}_agents_per_s"] = float(1.0 / per_agent)
    ratio = out["per_agent_ratio"].get("ego", float("nan"))
    out["accept"] = {
        "time_linear_in_n": bool(out["r2_time_vs_n"] >= 0.95),
        "per_agent_flat": bool(ratio <= 1.2),
    }
    return out


def format_summary(summary: Mapping[str, Any]) -> str:
    """Human-readable lines of :func:`summarise` (the CLI prints them)."""
    s = summary
    yes = {True: "yes", False: "NO"}
    lines = [f"cost benchmark ({s['device']}, {s['clock']}):"]
    for method, fit in s["fit"].items():
        lines.append(f"  theory fit t = a K(|V|d^2+|E|d) + b [{method}]: R^2 = {fit['r2']:.4f}"
                     f"  a = {fit['a']:.3e} s  b = {fit['b'] * 1e6:.1f} us")
    two = s["fit_two_terms"]
    lines.append(f"  two-constant fit [batched]: R^2 = {two['r2']:.4f}  a_v(|V|d^2) = "
                 f"{two['a_v']:.3e} s  a_e(|E|d) = {two['a_e']:.3e} s  b = {two['b'] * 1e6:.1f} us")
    lines.append(f"  centralised time vs N: R^2 = {s['r2_time_vs_n']:.4f} (>= 0.95: "
                 f"{yes[s['accept']['time_linear_in_n']]}); exponent of N for N >= "
                 f"{s['base_n_agents']}: {s['exponent_n']:.3f}")
    for sweep, e in s["exponents"].items():
        lines.append(f"  axis {sweep}: time ~ x^{e['measured']:.2f} (theory x^{e['theory']:.2f}) "
                     f"for {e['from']:g} <= {sweep} <= {e['to']:g}")
    for sweep, r2 in s["sweep_r2"].items():
        lines.append(f"  axis {sweep}: R^2 of time vs theory within the sweep = {r2:.4f}; max "
                     f"|rel residual| of the global fit = {s['sweep_max_rel_residual'][sweep]:.2f}")
    for method, ratio in s["per_agent_ratio"].items():
        per = ", ".join(f"{n}: {t * 1e6:.2f}" for n, t in s["per_agent_s"][method].items())
        lines.append(f"  decentralised per-agent max/min, N <= 10000 [{method}]: {ratio:.3f}"
                     f"  (us by N: {per})")
    flat = yes[s["accept"]["per_agent_flat"]]
    lines.append(f"  per-agent time flat (ego, max/min <= 1.2): {flat}")
    if "swarm_marginal" in s:
        m = s["swarm_marginal"]
        lines.append(f"  swarm call = {m['per_call_s'] * 1e6:.1f} us + N x "
                     f"{m['per_agent_s'] * 1e6:.3f} us (R^2 = {m['r2']:.4f})")
    for key, value in s["throughput"].items():
        if value is not None:
            lines.append(f"  throughput {key.removesuffix('_agents_per_s')}: {value:,.0f} agents/s")
    return "\n".join(lines)


def full_summary(df: pd.DataFrame) -> dict[str, dict[str, Any]]:
    """:func:`summarise` per device and clock (CPU time only where measured)."""
    out = {}
    for device in sorted(set(df.device)):
        for col in TIME_COLUMNS:
            if df.loc[df.device == device, col].notna().any():
                out[f"{device}/{col}"] = summarise(df, device, col)
    return out

