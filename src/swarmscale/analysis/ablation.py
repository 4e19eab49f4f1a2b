"""Ablation analysis: each variant of a group against the paper policy.

For one ablation group (``ablations.groups`` in the config) and each task:

* :func:`compare_to_reference`: at every evaluated N, the variant's mean
  terminal distance minus the reference variant's, with the training seed as
  the unit: the two variants are independent training runs (their seed
  numbers may overlap, but they are never paired by seed), evaluated on the
  same episodes (episode e starts from the same state for every policy), so
  the test is :func:`swarmscale.analysis.stats.crossed_contrast` with two groups
  (Welch-like over seeds plus the episode part of the paired per-episode
  difference). Two-sided, Holm across every (task, variant, N) of the
  group: the group's per-N rows are one exploratory family.
* :func:`degradation_beyond`: the slope of terminal distance in N for
  N >= 2 * N_train, per variant (one-sample contrast) and minus the
  reference's slope (two-sample contrast, shared per-N part from the lack
  of fit of a line), which says whether the variant *reduces the
  degradation beyond 2 x N_train* (Insight 5 and Section 6.1); Holm across
  the group's (task, variant) differences, a second family.

Each group is its own family so that adding or removing a group never
changes another group's verdicts. Pure functions over the evaluation table
(``docs/METRICS.md``); the IQM columns are descriptive (the figure's values,
with a seed-level bootstrap CI from the given Generator).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from swarmscale.analysis import stats

METRIC = "terminal_distance"
LEVEL = 0.95
COMPARISON_COLUMNS = [
    "group", "task", "variant", "reference", "n_agents", "n_seeds", "n_seeds_reference",
    "n_episodes", "unit", "iqm", "ci_low", "ci_high", "ref_iqm", "diff", "diff_ci_low",
    "diff_ci_high", "statistic", "df", "p_value", "p_holm", "verdict",
]
"""Columns of ``comparisons.parquet`` (docs/METRICS.md)."""
DEGRADATION_COLUMNS = [
    "group", "task", "variant", "reference", "knot", "n_seeds", "n_sizes", "slope",
    "slope_ci_low", "slope_ci_high", "diff", "diff_ci_low", "diff_ci_high", "statistic", "df",
    "p_value", "p_holm", "verdict",
]
"""Columns of ``degradation.parquet`` (docs/METRICS.md)."""


def _cube(df: pd.DataFrame, metric: str, sizes: Sequence[int]) -> tuple[np.ndarray, list[int]]:
    """y[seed, size, episode] over the episodes complete for every seed and size."""
    mean = df[df["n_agents"].isin(sizes)].groupby(["seed", "n_agents", "episode"])[metric].mean()
    if mean.empty:
        return np.empty((0, len(sizes), 0)), []
    seeds = sorted(mean.index.get_level_values("seed").unique())
    eps = sorted(mean.index.get_level_values("episode").unique())
    full = pd.MultiIndex.from_product([seeds, list(sizes), eps])
    y = mean.reindex(full).to_numpy(float).reshape(len(seeds), len(sizes), len(eps))
    ok = np.all(np.isfinite(y), axis=(0, 1))
    return y[:, :, ok], [e for e, k in zip(eps, ok, strict=True) if k]


def _pair(var_df: pd.DataFrame, ref_df: pd.DataFrame, metric: str,
          sizes: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """Both cubes restricted to the episodes they share."""
    a, ea = _cube(var_df, metric, sizes)
    b, eb = _cube(ref_df, metric, sizes)
    common = sorted(set(ea) & set(eb))
    return (a[:, :, [ea.index(e) for e in common]], b[:, :, [eb.index(e) for e in common]])


def _holm_verdicts(out: pd.DataFrame, tested: pd.Series, alpha: float,
                   words: tuple[str, str, str]) -> None:
    """Holm over the tested rows; the sign of ``diff`` names the direction."""
    out["p_holm"] = np.nan
    if tested.any():
        adj, _ = stats.holm(out.loc[tested, "p_value"].to_numpy(float), alpha)
        out.loc[tested, "p_holm"] = adj
        sig = out["p_holm"] < alpha
        out.loc[tested, "verdict"] = np.where(
            sig[tested] & (out.loc[tested, "diff"] < 0), words[0],
            np.where(sig[tested] & (out.loc[tested, "diff"] > 0), words[1], words[2]))


def compare_to_reference(
    eval_df: pd.DataFrame,
    group: str,
    variants: Sequence[str],
    rng: np.random.Generator,
    reference: str = "dgql",
    metric: str = METRIC,
    n_boot: int = 1000,
    alpha: float = 0.05,
) -> pd.DataFrame:
    """eval_df: one row per evaluation episode; one row per (task, variant, N) of the group.

    Columns :data:`COMPARISON_COLUMNS`: ``diff`` is the variant's mean minus
    the reference's (negative = closer to the goal = better) with its t-interval
    over seeds and shared episodes; ``verdict`` is "better", "worse" or "no
    difference" at ``alpha`` after Holm across the group's rows, or "not
    tested" when a side has no data or fewer than two seeds (two learned
    policies cannot be compared on one seed). ``iqm``/``ref_iqm`` (with a
    seed-level bootstrap CI from ``rng``) describe the figure's values.
    """
    rows = []
    for task, sub in eval_df.groupby("task", sort=True):
        ref = sub[sub["variant"] == reference]
        for variant in variants:
            if variant == reference:
                continue
            var = sub[sub["variant"] == variant]
            for n in sorted(set(sub["n_agents"])):
                v_n, r_n = var[var["n_agents"] == n], ref[ref["n_agents"] == n]
                row = {"group": group, "task": task, "variant": variant, "reference": reference,
                       "n_agents": int(n), "n_seeds": int(v_n["seed"].nunique()),
                       "n_seeds_reference": int(r_n["seed"].nunique()), "unit": "seeds"}
                if v_n.empty or r_n.empty:
                    rows.append({**row, "verdict": "not tested"})
                    continue
                est, lo, hi = stats.iqm_bootstrap_ci(stats.seed_episode_matrix(v_n, metric),
                                                     rng, n_boot)
                row.update(iqm=est, ci_low=lo, ci_high=hi,
                           ref_iqm=stats.iqm(stats.seed_episode_matrix(r_n, metric)))
                a, b = _pair(v_n, r_n, metric, [n])
                if min(a.shape[0], b.shape[0]) < 2 or a.shape[2] == 0:
                    rows.append({**row, "verdict": "not tested"})
                    continue
                res = stats.crossed_contrast([a, b])
                dlo, dhi = res.ci(LEVEL)
                rows.append({**row, "n_episodes": a.shape[2], "diff": res.estimate,
                             "diff_ci_low": dlo, "diff_ci_high": dhi, "statistic": res.t,
                             "df": res.df, "p_value": res.p_value("two-sided")})
    out = pd.DataFrame(rows).reindex(columns=COMPARISON_COLUMNS)
    if out.empty:
        return out
    out["verdict"] = out["verdict"].astype(object)
    tested = out["verdict"].isna()
    out.loc[tested, "verdict"] = "no significant difference"
    _holm_verdicts(out, tested, alpha, ("better", "worse", "no significant difference"))
    return out


def degradation_beyond(
    eval_df: pd.DataFrame,
    group: str,
    variants: Sequence[str],
    n_train: int,
    reference: str = "dgql",
    metric: str = METRIC,
    level: float = LEVEL,
    alpha: float = 0.05,
) -> pd.DataFrame:
    """eval_df: one row per evaluation episode; one row per (task, variant) of the group.

    ``slope``: OLS slope of ``metric`` in N over the sizes N >= 2 * n_train
    (metres per agent), averaged over seeds and episodes, with its t-interval
    (crossed variance, shared per-N part when there are >= 3 sizes);
    ``diff``: slope minus the reference's slope (two samples of seeds on shared
    episodes); ``verdict``: "reduces degradation" / "increases degradation"
    (Holm across the group's differences at ``alpha``), "no clear
    difference", "reference", or "not tested" (fewer than two seeds or two
    sizes at or beyond 2 N_train on either side).
    """
    knot = 2 * n_train
    rows = []
    for task, sub in eval_df.groupby("task", sort=True):
        sizes = sorted(int(n) for n in set(sub["n_agents"]) if n >= knot)
        ref_df = sub[sub["variant"] == reference]
        for variant in variants:
            var_df = sub[sub["variant"] == variant]
            row = {"group": group, "task": task, "variant": variant, "reference": reference,
                   "knot": knot, "n_seeds": int(var_df["seed"].nunique()),
                   "n_sizes": len(sizes)}
            a, b = _pair(var_df, ref_df, metric, sizes)
            if len(sizes) < 2 or min(a.shape[0], b.shape[0]) < 2 or a.shape[2] == 0:
                rows.append({**row, "verdict": "not tested"})
                continue
            x = np.array(sizes, float)
            design = stats.linear_design(x) if len(sizes) >= 3 else None
            contrast = (x - x.mean()) / np.sum((x - x.mean()) ** 2)
            own = stats.crossed_contrast([a], contrast, design)
            lo, hi = own.ci(level)
            row.update(slope=own.estimate, slope_ci_low=lo, slope_ci_high=hi)
            if variant == reference:
                rows.append({**row, "diff": 0.0, "diff_ci_low": 0.0, "diff_ci_high": 0.0,
                             "verdict": "reference"})
                continue
            res = stats.crossed_contrast([a, b], contrast, design)
            dlo, dhi = res.ci(level)
            rows.append({**row, "diff": res.estimate, "diff_ci_low": dlo, "diff_ci_high": dhi,
                         "statistic": res.t, "df": res.df, "p_value": res.p_value("two-sided")})
    out = pd.DataFrame(rows).reindex(columns=DEGRADATION_COLUMNS)
    if out.empty:
        return out
    out["verdict"] = out["verdict"].astype(object)
    tested = out["verdict"].isna()
    _holm_verdicts(out, tested, alpha,
                   ("reduces degradation", "increases degradation", "no clear difference"))
    return out


def summary_html(group: str, comparisons: pd.DataFrame, degradation: pd.DataFrame) -> str:
    """An HTML section for the report: statements, the degradation table, per-N verdicts."""
    parts = [f"<h2>Ablation group: {group}</h2>"]
    if degradation.empty:
        parts.append("<p>No evaluation data for this group.</p>")
    for _, r in degradation.iterrows():
        if r["verdict"] == "reference" or r["variant"] == r["reference"]:
            continue
        if r["verdict"] == "not tested":
            parts.append(f"<p><b>{r['task']}, {r['variant']}</b>: not tested (missing data, "
                         f"fewer than two seeds, or fewer than two sizes at or beyond "
                         f"N = {r['knot']}).</p>")
            continue
        parts.append(
            f"<p><b>{r['task']}, {r['variant']}</b> vs {r['reference']}: slope of terminal "
            f"distance beyond N = {r['knot']} is {r['slope']:.4f} m/agent "
            f"(95% CI {r['slope_ci_low']:.4f} to {r['slope_ci_high']:.4f}); difference "
            f"{r['diff']:+.4f} (CI {r['diff_ci_low']:+.4f} to {r['diff_ci_high']:+.4f}): "
            f"<b>{r['verdict']}</b> ({r['n_seeds']} seeds, seed as the unit; Holm p = "
            f"{r['p_holm']:.2g} across this group's differences).</p>"
        )
    if not comparisons.empty:
        counts = comparisons.groupby(["task", "variant", "verdict"]).size().unstack(fill_value=0)
        parts.append("<h3>Comparison with the reference at each N (seeds as the unit, shared "
                     "episodes; Holm across the group's tasks, variants and N)</h3>")
        parts.append(counts.to_html())
        parts.append("<h3>Per N</h3>")
        parts.append(comparisons.to_html(index=False, float_format=lambda x: f"{x:.4g}"))
    if not degradation.empty:
        parts.append("<h3>Degradation beyond 2 x N_train</h3>")
        parts.append(degradation.to_html(index=False, float_format=lambda x: f"{x:.4g}"))
    return "\n".join(parts)
