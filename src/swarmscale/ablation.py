"""Ablation analysis: each variant of a group against the paper policy.

For one ablation group (``ablations.groups`` in the config) and each task:

* :func:`compare_to_reference`: at every evaluated N, the variant's terminal
  distance (IQM with a seed-level bootstrap CI) against the reference
  variant's, with a paired Wilcoxon signed-rank test over evaluation episodes
  (episode ``e`` at size N starts from the same state for every policy; each
  policy's value for an episode is the mean over its training seeds), a
  Vargha-Delaney A12 and Holm's correction across N.
* :func:`degradation_beyond`: the slope of terminal distance in N beyond
  ``2 * N_train`` (per seed, least squares over the seed's mean per N), its
  t-interval over seeds, and the difference to the reference variant's slope,
  which says whether the variant *reduces the degradation beyond 2 x N_train*
  (Insight 5 and Section 6.1 of the paper).

Pure functions over the evaluation table (``docs/METRICS.md``); every
resampling takes an explicit :class:`numpy.random.Generator`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
import scipy.stats

from swarmscale import stats

METRIC = "terminal_distance"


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

    Columns: ``group, task, variant, reference, n_agents, n_seeds, iqm, ci_low,
    ci_high, ref_iqm, median_diff`` (variant minus reference, per episode),
    ``statistic, p_value, p_holm, a12`` (P(variant > reference): above 0.5
    means larger distances, i.e. worse), ``verdict`` ("better", "worse",
    "no difference" at ``alpha`` after Holm across N; "not tested" when either
    side has no data).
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
                       "n_agents": int(n), "n_seeds": int(v_n["seed"].nunique())}
                if v_n.empty or r_n.empty:
                    rows.append({**row, "verdict": "not tested"})
                    continue
                scores = stats.seed_episode_matrix(v_n, metric)
                est, lo, hi = stats.iqm_bootstrap_ci(scores, rng, n_boot)
                per_ep = pd.concat(
                    [v_n.groupby("episode")[metric].mean().rename("v"),
                     r_n.groupby("episode")[metric].mean().rename("r")], axis=1,
                ).dropna()
                test = stats.wilcoxon_paired(per_ep["v"].to_numpy(), per_ep["r"].to_numpy())
                rows.append({
                    **row, "iqm": est, "ci_low": lo, "ci_high": hi,
                    "ref_iqm": stats.iqm(stats.seed_episode_matrix(r_n, metric)),
                    "median_diff": float(np.median(per_ep["v"] - per_ep["r"])),
                    "statistic": test.statistic, "p_value": test.p_value,
                    "a12": stats.a12(v_n[metric].to_numpy(), r_n[metric].to_numpy()),
                })
    out = pd.DataFrame(rows)
    if out.empty:
        return out
    out["p_holm"] = np.nan
    tested = out["verdict"].isna() if "verdict" in out else pd.Series(True, index=out.index)
    out.loc[tested, "verdict"] = "no difference"
    for _, idx in out[tested].groupby(["task", "variant"]).groups.items():
        p = out.loc[idx, "p_value"].to_numpy(dtype=float)
        adj, _ = stats.holm(p, alpha)
        out.loc[idx, "p_holm"] = adj
        sig = adj < alpha
        out.loc[idx, "verdict"] = np.where(
            sig & (out.loc[idx, "median_diff"] < 0), "better",
            np.where(sig & (out.loc[idx, "median_diff"] > 0), "worse", "no difference"),
        )
    return out


def _slopes(df: pd.DataFrame, metric: str, lo_n: int) -> np.ndarray:
    """Per-seed least-squares slope of the seed's mean metric vs N, for N >= lo_n."""
    part = df[df["n_agents"] >= lo_n]
    out = []
    for _, seed_df in part.groupby("seed"):
        curve = seed_df.groupby("n_agents")[metric].mean()
        if len(curve) >= 2:
            out.append(np.polyfit(curve.index.to_numpy(float), curve.to_numpy(float), 1)[0])
    return np.asarray(out, dtype=float)


def degradation_beyond(
    eval_df: pd.DataFrame,
    group: str,
    variants: Sequence[str],
    n_train: int,
    reference: str = "dgql",
    metric: str = METRIC,
    level: float = 0.95,
) -> pd.DataFrame:
    """eval_df: one row per evaluation episode; one row per (task, variant) of the group.

    ``slope``: mean over seeds of the per-seed slope of ``metric`` in N for
    N >= 2 * n_train (metres per agent), with a t-interval over seeds;
    ``diff``: slope minus the reference's slope with a Welch t-interval (seeds
    of the two variants are independent training runs; with the 2-3 seeds of
    an ablation a bootstrap CI would be far too narrow); ``verdict``: "reduces
    degradation" (CI of diff below 0), "increases degradation" (above 0), "no
    clear difference", or "not tested" (fewer than two seeds with two sizes at
    or beyond 2 N_train on either side).
    """
    knot = 2 * n_train
    rows = []
    for task, sub in eval_df.groupby("task", sort=True):
        ref = _slopes(sub[sub["variant"] == reference], metric, knot)
        for variant in variants:
            s = _slopes(sub[sub["variant"] == variant], metric, knot)
            row = {"group": group, "task": task, "variant": variant, "reference": reference,
                   "knot": knot, "n_seeds": int(s.size)}
            if s.size < 2 or ref.size < 2:
                rows.append({**row, "verdict": "not tested"})
                continue
            lo, hi = scipy.stats.ttest_1samp(s, 0.0).confidence_interval(level)
            if variant == reference:
                dlo = dhi = 0.0
                verdict = "reference"
            else:
                welch = scipy.stats.ttest_ind(s, ref, equal_var=False)
                dlo, dhi = welch.confidence_interval(level)
                if dhi < 0:
                    verdict = "reduces degradation"
                elif dlo > 0:
                    verdict = "increases degradation"
                else:
                    verdict = "no clear difference"
            rows.append({**row, "slope": float(s.mean()), "slope_ci_low": float(lo),
                         "slope_ci_high": float(hi), "diff": float(s.mean() - ref.mean()),
                         "diff_ci_low": float(dlo), "diff_ci_high": float(dhi),
                         "verdict": verdict})
    return pd.DataFrame(rows)


def summary_html(group: str, comparisons: pd.DataFrame, degradation: pd.DataFrame) -> str:
    """An HTML section for the report: statements, the degradation table, per-N verdicts."""
    parts = [f"<h2>Ablation group: {group}</h2>"]
    if degradation.empty:
        parts.append("<p>No evaluation data for this group.</p>")
    for _, r in degradation.iterrows():
        if r["verdict"] in ("reference",):
            continue
        if r["verdict"] == "not tested":
            parts.append(f"<p><b>{r['task']}, {r['variant']}</b>: not tested (missing data or "
                         f"fewer than two sizes at or beyond N = {r['knot']}).</p>")
            continue
        parts.append(
            f"<p><b>{r['task']}, {r['variant']}</b> vs {r['reference']}: slope of terminal "
            f"distance beyond N = {r['knot']} is {r['slope']:.4f} m/agent "
            f"(95% CI {r['slope_ci_low']:.4f} to {r['slope_ci_high']:.4f}); difference "
            f"{r['diff']:+.4f} (CI {r['diff_ci_low']:+.4f} to {r['diff_ci_high']:+.4f}): "
            f"<b>{r['verdict']}</b> ({r['n_seeds']} seeds).</p>"
        )
    if not comparisons.empty:
        counts = comparisons.groupby(["task", "variant", "verdict"]).size().unstack(fill_value=0)
        parts.append("<h3>Paired comparison with the reference at each N (Holm across N)</h3>")
        parts.append(counts.to_html())
        parts.append("<h3>Per N</h3>")
        parts.append(comparisons.to_html(index=False, float_format=lambda x: f"{x:.4g}"))
    if not degradation.empty:
        parts.append("<h3>Degradation beyond 2 x N_train</h3>")
        parts.append(degradation.to_html(index=False, float_format=lambda x: f"{x:.4g}"))
    return "\n".join(parts)
