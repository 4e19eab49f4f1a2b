"""Evaluate the paper's claims (``config/claims.yaml``) on the result tables.

Each claim names a test from :data:`TESTS`:

``paired_per_n``
    At each N, the per-episode metric of ``variant`` (mean over training
    seeds, so each start state is one unit) against a reference on the same
    episodes: another variant (``against: {variant: ...}``, paired on
    ``(n_agents, episode)``) or another column of the same rows
    (``against: {column: ...}``). Wilcoxon signed-rank, one- or two-sided,
    Holm across N; effect = A12 = P(variant > reference) with a paired
    bootstrap CI, at the least favourable N.
``trend_over_n``
    Page's L test with seeds as blocks over the sorted sizes (per-seed mean of
    the metric per N), plus the pooled Spearman rho of metric vs N with a
    seed-level cluster bootstrap CI as the effect.
``near_zero_per_n``
    At each N, one-sided t-test that the mean per-episode metric is below
    ``threshold``; Holm across N; effect = the largest per-N mean.
``hinge``
    MixedLM ``y ~ n + max(0, n - knot) + (1 | seed)`` on per-seed means,
    one-sided Wald test of the hinge slope; effect = hinge slope, Wald CI.
``learning_onset``
    Onset episode per seed (:func:`swarmscale.stats.learning_onset`);
    equivalence (TOST, one-sided Wilcoxon against both band edges) with
    ``paper_value +- tolerance``; effect = median onset, bootstrap CI.
``trend_over_episodes``
    Per-seed Spearman rho of the metric vs training episode, one-sample
    Wilcoxon over seeds; effect = pooled rho with a seed-cluster bootstrap CI.
``variability_shrinks``
    Across-seed SD of the metric per training episode, late window vs the
    mid-training window, one-sided Mann-Whitney; effect = A12.
``slope_vs_variants``
    Per-seed OLS slope of the metric on N for dgql and for each listed
    variant, one-sided Mann-Whitney per variant, Holm across variants.

Multiplicity: within a claim that must hold at every N (``require:
all_sizes``), the claim's p-value is the largest Holm-adjusted per-N p-value
(intersection-union); then Holm runs across every tested row of the table.
The opposite-direction p-values get the same treatment and decide
"not reproduced". Randomness: each (claim, task) gets its own Generator
seeded from ``report.seed`` and the claim id, so reruns are bit-identical and
independent of claim order.
"""

from __future__ import annotations

import logging
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import scipy.stats
import yaml

from swarmscale import stats

logger = logging.getLogger(__name__)

__all__ = [
    "SUMMARY_COLUMNS",
    "DETAIL_COLUMNS",
    "VERDICTS",
    "TESTS",
    "NotTestedError",
    "load_claims",
    "evaluate_claims",
    "write_claims",
]

VERDICTS = ("reproduced", "not reproduced", "inconclusive", "not tested")
SUMMARY_COLUMNS = [
    "claim_id", "task", "claim", "test", "metric", "variant", "statistic", "p_value",
    "p_adjusted", "effect", "effect_ci_low", "effect_ci_high", "effect_name", "alpha",
    "verdict", "detail", "source",
]
DETAIL_COLUMNS = [
    "claim_id", "task", "n_agents", "against", "statistic", "p_value", "p_adjusted",
    "p_opposite_adjusted", "effect", "effect_ci_low", "effect_ci_high", "n_units",
]
DEFAULT_N_TRAIN = 10


class NotTestedError(Exception):
    """The data cannot test this claim (missing variant, table, column or sizes)."""


@dataclass
class Outcome:
    """What one test returns before the cross-claim Holm step."""

    statistic: float
    p_claim: float
    p_opposite: float
    effect: float
    ci_low: float
    ci_high: float
    effect_name: str
    detail: str
    failed: bool = False
    rows: list[dict[str, Any]] = field(default_factory=list)


@dataclass(frozen=True)
class Context:
    """Shared evaluation settings."""

    seed: int
    n_boot: int
    n_train: int

    def rng(self, claim_id: str, task: str) -> np.random.Generator:
        """Return the Generator of one (claim, task), a function of the seed and names only."""
        key = zlib.crc32(f"{claim_id}|{task}".encode())
        return np.random.default_rng(np.random.SeedSequence([int(self.seed), key]))


# --------------------------------------------------------------------------- loading


def load_claims(path: str | Path) -> list[dict[str, Any]]:
    """Read ``claims.yaml`` and return its claims with the defaults filled in.

    Args:
        path: Path of the YAML file.

    Returns:
        One dict per claim.

    Raises:
        ValueError: On a missing key, duplicate id or unknown test.

    """
    with open(path, encoding="utf-8") as fh:
        doc = yaml.safe_load(fh) or {}
    return normalise_claims(doc)


def normalise_claims(doc: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Validate a parsed claims document and fill in ``defaults``.

    Args:
        doc: The parsed YAML (keys ``defaults`` and ``claims``).

    Returns:
        One dict per claim.

    Raises:
        ValueError: Naming the claim and the key that is wrong.

    """
    defaults = dict(doc.get("defaults") or {})
    raw = doc.get("claims")
    if not isinstance(raw, list) or not raw:
        raise ValueError("claims: expected a non-empty list of claims")
    out, seen = [], set()
    for i, c in enumerate(raw):
        claim = {**defaults, **c}
        cid = claim.get("id", f"#{i}")
        for key in ("id", "text", "tasks", "table", "metric", "test", "direction"):
            if key not in claim:
                raise ValueError(f"claims[{cid}].{key}: required key missing")
        if cid in seen:
            raise ValueError(f"claims[{cid}].id: duplicate id")
        seen.add(cid)
        if claim["test"] not in TESTS:
            raise ValueError(
                f"claims[{cid}].test: unknown test {claim['test']!r}; known: {sorted(TESTS)}"
            )
        _check_claim(claim)
        if isinstance(claim["tasks"], str):
            claim["tasks"] = [claim["tasks"]]
        claim["alpha"] = float(claim.get("alpha", 0.05))
        claim["text"] = " ".join(str(claim["text"]).split())
        out.append(claim)
    return out


REQUIRED_PARAMS = {
    "paired_per_n": ("against",),
    "near_zero_per_n": ("threshold",),
    "learning_onset": ("paper_value", "tolerance"),
    "slope_vs_variants": ("variants",),
}


def _check_claim(claim: Mapping[str, Any]) -> None:
    cid, test = claim["id"], claim["test"]
    want = ("equivalent",) if test == "learning_onset" else ("less", "greater")
    if claim["direction"] not in want:
        raise ValueError(f"claims[{cid}].direction: expected one of {want} for test {test}, "
                         f"got {claim['direction']!r}")
    for key in REQUIRED_PARAMS.get(test, ()):
        if key not in claim:
            raise ValueError(f"claims[{cid}].{key}: required by test {test}")
    if claim.get("normalise", "none") not in (None, "none", "sqrt_n"):
        raise ValueError(f"claims[{cid}].normalise: expected none | sqrt_n")
    if claim.get("alternative", "one-sided") not in ("one-sided", "two-sided"):
        raise ValueError(f"claims[{cid}].alternative: expected one-sided | two-sided")
    if test == "paired_per_n" and not ({"variant", "column"} & set(claim["against"] or {})):
        raise ValueError(f"claims[{cid}].against: needs 'variant' or 'column'")


# --------------------------------------------------------------------------- helpers


def _rows(tables: Mapping[str, pd.DataFrame], claim: Mapping[str, Any], task: str,
          variant: str) -> pd.DataFrame:
    name = claim["table"]
    df = tables.get(name)
    if df is None or len(df) == 0:
        raise NotTestedError(f"table {name!r} is missing or empty")
    if claim["metric"] not in df.columns:
        raise NotTestedError(f"column {claim['metric']!r} is not in table {name!r}")
    sub = df[(df["task"] == task) & (df["variant"] == variant)]
    if len(sub) == 0:
        raise NotTestedError(f"variant {variant!r} has no rows for task {task!r} in {name!r}")
    return sub


def _n_train(tables: Mapping[str, pd.DataFrame]) -> int:
    for name in ("eval", "train"):
        df = tables.get(name)
        if df is not None and "n_train" in df.columns and df["n_train"].notna().any():
            return int(df["n_train"].dropna().mode().iloc[0])
    return DEFAULT_N_TRAIN


def _select_sizes(df: pd.DataFrame, claim: Mapping[str, Any], ctx: Context) -> list[int]:
    available = sorted(int(n) for n in df["n_agents"].dropna().unique())
    spec = claim.get("sizes", "zero_shot")
    if spec == "zero_shot":
        sizes = [n for n in available if n > ctx.n_train]
    elif spec == "all":
        sizes = available
    else:
        sizes = [int(n) for n in spec if int(n) in available]
    if not sizes:
        raise NotTestedError(f"no evaluated sizes match sizes={spec!r} (have {available})")
    return sizes


def _metric(df: pd.DataFrame, claim: Mapping[str, Any]) -> pd.Series:
    y = df[claim["metric"]].astype(float)
    norm = claim.get("normalise", "none")
    if norm in (None, "none"):
        return y
    if norm == "sqrt_n":
        return y / np.sqrt(df["n_agents"].astype(float))
    raise ValueError(f"claims[{claim['id']}].normalise: expected none | sqrt_n, got {norm!r}")


def _seed_by_size(df: pd.DataFrame, claim: Mapping[str, Any], sizes: list[int]) -> pd.DataFrame:
    d = df[df["n_agents"].isin(sizes)].assign(_y=_metric(df, claim))
    mat = d.groupby(["seed", "n_agents"])["_y"].mean().unstack("n_agents")
    return mat.reindex(columns=sizes)


def _one_sided(direction: str) -> str:
    if direction not in ("less", "greater"):
        raise ValueError(f"direction: expected less | greater here, got {direction!r}")
    return direction


def _opposite(direction: str) -> str:
    return "greater" if direction == "less" else "less"


def _fmt(x: float, digits: int = 3) -> str:
    return "nan" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"


def _combine_all_sizes(p_claim: np.ndarray, p_opp: np.ndarray, alpha: float):
    adj_c, _ = stats.holm(p_claim, alpha)
    adj_o, _ = stats.holm(p_opp, alpha)
    return adj_c, adj_o


# --------------------------------------------------------------------------- tests


def _test_paired_per_n(claim, task, tables, ctx) -> Outcome:
    variant = claim["variant"]
    direction = _one_sided(claim["direction"])
    two_sided = claim.get("alternative", "one-sided") == "two-sided"
    metric = claim["metric"]
    df = _rows(tables, claim, task, variant)
    sizes = _select_sizes(df, claim, ctx)
    against = claim.get("against") or {}
    a = df[df["n_agents"].isin(sizes)].groupby(["n_agents", "episode"])[metric].mean()
    if "variant" in against:
        ref_name = str(against["variant"])
        ref_df = _rows(tables, claim, task, ref_name)
        b = ref_df.groupby(["n_agents", "episode"])[metric].mean()
    elif "column" in against:
        ref_name = str(against["column"])
        if ref_name not in df.columns:
            raise NotTestedError(f"column {ref_name!r} is not in table {claim['table']!r}")
        b = df[df["n_agents"].isin(sizes)].groupby(["n_agents", "episode"])[ref_name].mean()
    else:
        raise ValueError(f"claims[{claim['id']}].against: needs 'variant' or 'column'")
    pair = pd.concat({"a": a, "b": b}, axis=1, join="inner").dropna()
    sizes = [n for n in sizes if n in pair.index.get_level_values("n_agents")]
    if not sizes:
        raise NotTestedError(f"{variant!r} and {ref_name!r} share no evaluated (N, episode)")
    rng = ctx.rng(claim["id"], task)
    rows, pc, po = [], [], []
    for n in sizes:
        p = pair.xs(n, level="n_agents")
        x, y = p["a"].to_numpy(), p["b"].to_numpy()
        if two_sided:
            res = stats.wilcoxon_paired(x, y, "two-sided")
            med = float(np.median(x - y))
            toward = (med < 0) if direction == "less" else (med > 0)
            p_c = res.p_value if toward else 1.0
            p_o = res.p_value if (not toward and med != 0) else 1.0
        else:
            res = stats.wilcoxon_paired(x, y, direction)
            p_c = res.p_value
            p_o = stats.wilcoxon_paired(x, y, _opposite(direction)).p_value
        eff, lo, hi = stats.a12_bootstrap_ci(x, y, rng, ctx.n_boot, paired=True)
        pc.append(p_c)
        po.append(p_o)
        rows.append(dict(n_agents=n, against=ref_name, statistic=res.statistic, p_value=p_c,
                         effect=eff, effect_ci_low=lo, effect_ci_high=hi, n_units=res.n,
                         _mean_a=float(x.mean()), _mean_b=float(y.mean())))
    adj_c, adj_o = _combine_all_sizes(np.array(pc), np.array(po), claim["alpha"])
    for r, c, o in zip(rows, adj_c, adj_o, strict=True):
        r["p_adjusted"], r["p_opposite_adjusted"] = c, o
    worst = int(np.nanargmax(adj_c)) if np.isfinite(adj_c).any() else 0
    w = rows[worst]
    word = {"less": "lower", "greater": "higher"}[direction]
    per_n = "; ".join(
        f"N={r['n_agents']}: {_fmt(r['_mean_a'])} vs {_fmt(r['_mean_b'])} "
        f"(A12 {_fmt(r['effect'], 2)}, p_Holm {_fmt(r['p_adjusted'], 2)})" for r in rows
    )
    n_sig = int(np.sum(adj_c < claim["alpha"]))
    n_opp = int(np.sum(adj_o < claim["alpha"]))
    detail = (
        f"{variant} {metric} is significantly {word} than {ref_name} at {n_sig} of "
        f"{len(sizes)} sizes and significantly the other way at {n_opp} "
        f"({'two' if two_sided else 'one'}-sided Wilcoxon per N over "
        f"{w['n_units']} paired episodes, Holm across N). Least favourable N={w['n_agents']}. "
        f"Mean {variant} vs {ref_name}: {per_n}."
    )
    for r in rows:
        r.pop("_mean_a"), r.pop("_mean_b")
    return Outcome(
        statistic=float(w["statistic"]), p_claim=float(np.nanmax(adj_c)),
        p_opposite=float(np.nanmin(adj_o)), effect=float(w["effect"]),
        ci_low=float(w["effect_ci_low"]), ci_high=float(w["effect_ci_high"]),
        effect_name=f"A12 P({variant} > {ref_name}) at N={w['n_agents']}",
        detail=detail, failed=n_opp > 0, rows=rows,
    )


def _test_trend_over_n(claim, task, tables, ctx) -> Outcome:
    variant = claim["variant"]
    direction = _one_sided(claim["direction"])
    df = _rows(tables, claim, task, variant)
    sizes = _select_sizes(df, claim, ctx)
    if len(sizes) < 3:
        raise NotTestedError(f"trend needs >= 3 sizes, have {sizes}")
    mat = _seed_by_size(df, claim, sizes).dropna()
    if len(mat) < 2:
        raise NotTestedError(f"trend needs >= 2 seeds with every size, have {len(mat)}")
    arr = mat.to_numpy()
    inc = direction == "greater"
    res = stats.page_trend(arr, increasing=inc)
    opp = stats.page_trend(arr, increasing=not inc)
    rho, lo, hi = stats.spearman_cluster_bootstrap(
        arr, np.array(sizes, float), ctx.rng(claim["id"], task), ctx.n_boot)
    means = arr.mean(axis=0)
    label = claim["metric"] + (" / sqrt(N)" if claim.get("normalise") == "sqrt_n" else "")
    detail = (
        f"Page's L = {_fmt(res.statistic, 6)} over {len(sizes)} sizes "
        f"(N={sizes[0]}..{sizes[-1]}) with {res.n} seeds as blocks, one-sided p = "
        f"{_fmt(res.p_value, 2)} for {'an increasing' if inc else 'a decreasing'} trend; "
        f"pooled Spearman rho = {_fmt(rho, 2)} (95% seed-cluster bootstrap CI "
        f"{_fmt(lo, 2)} to {_fmt(hi, 2)}). Mean {label}: "
        + ", ".join(f"N={n}: {_fmt(m)}" for n, m in zip(sizes, means, strict=True)) + "."
    )
    return Outcome(res.statistic, res.p_value, opp.p_value, rho, lo, hi,
                   f"Spearman rho ({label} vs N)", detail)


def _test_near_zero_per_n(claim, task, tables, ctx) -> Outcome:
    variant = claim["variant"]
    metric = claim["metric"]
    threshold = float(claim["threshold"])
    df = _rows(tables, claim, task, variant)
    if df[metric].notna().sum() == 0:
        raise NotTestedError(f"column {metric!r} is all NaN for {task}")
    sizes = _select_sizes(df, claim, ctx)
    per_ep = df[df["n_agents"].isin(sizes)].groupby(["n_agents", "episode"])[metric].mean()
    rng = ctx.rng(claim["id"], task)
    rows, pc, po = [], [], []
    for n in sizes:
        v = per_ep.xs(n, level="n_agents").dropna().to_numpy()
        res = stats.one_sample_mean_test(v, threshold, "less")
        opp = stats.one_sample_mean_test(v, threshold, "greater")
        m, lo, hi = stats.mean_bootstrap_ci(v, rng, ctx.n_boot)
        pc.append(res.p_value)
        po.append(opp.p_value)
        rows.append(dict(n_agents=n, against=f"threshold {threshold:g}", statistic=res.statistic,
                         p_value=res.p_value, effect=m, effect_ci_low=lo, effect_ci_high=hi,
                         n_units=res.n))
    adj_c, adj_o = _combine_all_sizes(np.array(pc), np.array(po), claim["alpha"])
    for r, c, o in zip(rows, adj_c, adj_o, strict=True):
        r["p_adjusted"], r["p_opposite_adjusted"] = c, o
    worst = int(np.nanargmax([r["effect"] for r in rows]))
    w = rows[worst]
    n_ok = int(np.sum(adj_c < claim["alpha"]))
    n_bad = int(np.sum(adj_o < claim["alpha"]))
    basis = ("The verdict of the near-zero claim rests on this count."
             if claim.get("verdict_basis", True)
             else "Reported for comparison; the near-zero verdict rests on the contact count.")
    detail = (
        f"Mean {metric} per episode is significantly below {threshold:g} at {n_ok} of "
        f"{len(sizes)} sizes and significantly above at {n_bad} (one-sided t-test per N over "
        f"{w['n_units']} episodes, Holm across N); largest mean {_fmt(w['effect'])} at "
        f"N={w['n_agents']} (95% CI {_fmt(w['effect_ci_low'])} to "
        f"{_fmt(w['effect_ci_high'])}). {basis}"
    )
    return Outcome(float(w["statistic"]), float(np.nanmax(adj_c)), float(np.nanmin(adj_o)),
                   float(w["effect"]), float(w["effect_ci_low"]), float(w["effect_ci_high"]),
                   f"max over N of mean {metric} per episode", detail, failed=n_bad > 0,
                   rows=rows)


def _test_hinge(claim, task, tables, ctx) -> Outcome:
    variant = claim["variant"]
    direction = _one_sided(claim["direction"])
    knot = float(claim.get("knot", 2 * ctx.n_train))
    df = _rows(tables, claim, task, variant)
    sizes = _select_sizes(df, claim, ctx)
    mat = _seed_by_size(df, claim, sizes)
    long = mat.stack().rename("y").reset_index()
    try:
        res = stats.hinge_mixedlm(long["y"].to_numpy(), long["n_agents"].to_numpy(float),
                                  long["seed"].to_numpy(), knot)
    except ValueError as exc:
        raise NotTestedError(str(exc)) from exc
    p_c = res.p_greater if direction == "greater" else res.p_less
    p_o = res.p_less if direction == "greater" else res.p_greater
    lo, hi = res.ci()
    detail = (
        f"MixedLM {claim['metric']} ~ n + max(0, n - {knot:g}) with a random intercept per "
        f"seed ({res.n_groups} seeds, {res.n_obs} seed x size means, N={sizes[0]}..{sizes[-1]}"
        f"{'' if res.converged else ', optimiser did not converge'}): slope below the knot "
        f"{_fmt(res.slope)} per agent, change beyond it {_fmt(res.hinge_slope)} "
        f"(SE {_fmt(res.hinge_se, 2)}, one-sided p = {_fmt(p_c, 2)}; 95% CI {_fmt(lo)} to "
        f"{_fmt(hi)})."
    )
    return Outcome(res.hinge_slope / res.hinge_se if res.hinge_se > 0 else float("nan"),
                   p_c, p_o, res.hinge_slope, lo, hi,
                   f"hinge slope (change in d{claim['metric']}/dN beyond N={knot:g})", detail)


def _train_matrix(df: pd.DataFrame, metric: str) -> tuple[pd.DataFrame, np.ndarray]:
    mat = df.groupby(["seed", "episode"])[metric].mean().unstack("episode").sort_index(axis=1)
    return mat, mat.columns.to_numpy(float)


def _test_learning_onset(claim, task, tables, ctx) -> Outcome:
    df = _rows(tables, claim, task, claim["variant"])
    mat, episodes = _train_matrix(df, claim["metric"])
    window = int(claim.get("window", 20))
    if mat.shape[1] < 2 * window:
        raise NotTestedError(f"onset needs >= {2 * window} episodes, have {mat.shape[1]}")
    # learning_onset interpolates missing episodes; its 0-based position -> episode label
    onsets = np.array([stats.learning_onset(r, window) for r in mat.to_numpy()]) + episodes[0]
    ok = onsets[np.isfinite(onsets)]
    paper, tol = float(claim["paper_value"]), float(claim["tolerance"])
    lo_b, hi_b = paper - tol, paper + tol
    if ok.size == 0:
        detail = (f"No seed's smoothed return rose above the midpoint of its initial and final "
                  f"level ({len(onsets)} seeds): no learning onset; the paper reports "
                  f"about {paper:g} episodes.")
        return Outcome(float("nan"), 1.0, 0.0, float("nan"), float("nan"), float("nan"),
                       "median onset episode", detail, failed=True)
    p_above_lo = stats.wilcoxon_paired(ok, np.full(ok.size, lo_b), "greater").p_value
    p_below_hi = stats.wilcoxon_paired(ok, np.full(ok.size, hi_b), "less").p_value
    p_equiv = max(p_above_lo, p_below_hi)
    p_out = min(1.0, 2 * min(stats.wilcoxon_paired(ok, np.full(ok.size, hi_b), "greater").p_value,
                             stats.wilcoxon_paired(ok, np.full(ok.size, lo_b), "less").p_value))
    med, lo, hi = stats.median_bootstrap_ci(ok, ctx.rng(claim["id"], task), ctx.n_boot)
    detail = (
        f"Median learning onset {_fmt(med, 4)} episodes (95% bootstrap CI {_fmt(lo, 4)} to "
        f"{_fmt(hi, 4)}; {ok.size} of {len(onsets)} seeds learned; per seed: "
        f"{', '.join(_fmt(o, 4) for o in onsets)}) against the paper's ~{paper:g} with the band "
        f"[{lo_b:g}, {hi_b:g}]; TOST p = {_fmt(p_equiv, 2)} (window {window} episodes, "
        f"{mat.shape[1]} episodes of training)."
    )
    return Outcome(med, p_equiv, p_out, med, lo, hi, "median onset episode", detail,
                   failed=bool(med < lo_b or med > hi_b) and p_out < claim["alpha"])


def _test_trend_over_episodes(claim, task, tables, ctx) -> Outcome:
    direction = _one_sided(claim["direction"])
    df = _rows(tables, claim, task, claim["variant"])
    mat, episodes = _train_matrix(df, claim["metric"])
    rhos = []
    for row in mat.to_numpy():
        ok = np.isfinite(row)
        if ok.sum() >= 3 and np.ptp(row[ok]) > 0:
            rhos.append(scipy.stats.spearmanr(episodes[ok], row[ok]).statistic)
    rhos = np.array(rhos, float)
    if rhos.size < 2:
        raise NotTestedError(f"need >= 2 seeds with a non-constant {claim['metric']} curve")
    zero = np.zeros(rhos.size)
    res = stats.wilcoxon_paired(rhos, zero, direction)
    opp = stats.wilcoxon_paired(rhos, zero, _opposite(direction))
    arr = mat.to_numpy()
    rho, lo, hi = stats.spearman_cluster_bootstrap(arr, episodes, ctx.rng(claim["id"], task),
                                                   min(ctx.n_boot, 500))
    detail = (
        f"Per-seed Spearman rho of {claim['metric']} vs episode: median "
        f"{_fmt(float(np.median(rhos)), 2)} over {rhos.size} seeds (one-sided Wilcoxon p = "
        f"{_fmt(res.p_value, 2)}); pooled rho {_fmt(rho, 2)} (95% seed-cluster bootstrap CI "
        f"{_fmt(lo, 2)} to {_fmt(hi, 2)}) over {arr.shape[1]} episodes."
    )
    return Outcome(float(np.median(rhos)), res.p_value, opp.p_value, rho, lo, hi,
                   f"Spearman rho ({claim['metric']} vs episode)", detail)


def _seed_slopes(mat: pd.DataFrame, sizes: list[int]) -> np.ndarray:
    x = np.array(sizes, float)
    out = []
    for row in mat.to_numpy():
        ok = np.isfinite(row)
        if ok.sum() >= 2:
            out.append(np.polyfit(x[ok], row[ok], 1)[0])
    return np.array(out, float)


def _test_slope_vs_variants(claim, task, tables, ctx) -> Outcome:
    direction = _one_sided(claim["direction"])
    base = claim["variant"]
    df = _rows(tables, claim, task, base)
    sizes = _select_sizes(df, claim, ctx)
    s_base = _seed_slopes(_seed_by_size(df, claim, sizes), sizes)
    present = []
    for v in claim.get("variants", []):
        try:
            present.append((v, _rows(tables, claim, task, v)))
        except NotTestedError:
            continue
    if not present:
        raise NotTestedError(f"none of the variants {claim.get('variants', [])} was evaluated")
    rng = ctx.rng(claim["id"], task)
    rows, pc, po = [], [], []
    for v, vdf in present:
        s_v = _seed_slopes(_seed_by_size(vdf, claim, sizes), sizes)
        if s_v.size < 2 or s_base.size < 2:
            continue
        res = scipy.stats.mannwhitneyu(s_v, s_base, alternative=direction)
        opp = scipy.stats.mannwhitneyu(s_v, s_base, alternative=_opposite(direction))
        eff, lo, hi = stats.a12_bootstrap_ci(s_v, s_base, rng, ctx.n_boot)
        pc.append(float(res.pvalue))
        po.append(float(opp.pvalue))
        rows.append(dict(n_agents=-1, against=v, statistic=float(res.statistic),
                         p_value=float(res.pvalue), effect=eff, effect_ci_low=lo,
                         effect_ci_high=hi, n_units=int(s_v.size),
                         _slope=float(np.median(s_v))))
    if not rows:
        raise NotTestedError("fewer than 2 seeds per variant to compare slopes")
    adj_c, adj_o = stats.holm(np.array(pc), claim["alpha"])[0], stats.holm(np.array(po))[0]
    for r, c, o in zip(rows, adj_c, adj_o, strict=True):
        r["p_adjusted"], r["p_opposite_adjusted"] = c, o
    best = int(np.nanargmin(adj_c))
    b = rows[best]
    detail = (
        f"Median per-seed slope of {claim['metric']} on N: {base} {_fmt(float(np.median(s_base)))}"
        f"; " + ", ".join(f"{r['against']} {_fmt(r['_slope'])} (p_Holm "
                          f"{_fmt(r['p_adjusted'], 2)})" for r in rows)
        + " (one-sided Mann-Whitney per variant, Holm across variants)."
    )
    for r in rows:
        r.pop("_slope")
    return Outcome(float(b["statistic"]), float(np.nanmin(adj_c)), float(np.nanmin(adj_o)),
                   float(b["effect"]), float(b["effect_ci_low"]), float(b["effect_ci_high"]),
                   f"A12 P(slope {b['against']} > slope {base})", detail, rows=rows)


def _test_variability_shrinks(claim, task, tables, ctx) -> Outcome:
    direction = _one_sided(claim["direction"])
    df = _rows(tables, claim, task, claim["variant"])
    mat, episodes = _train_matrix(df, claim["metric"])
    if mat.shape[0] < 3:
        raise NotTestedError(f"variability across seeds needs >= 3 seeds, have {mat.shape[0]}")
    sd = mat.std(axis=0, ddof=1).to_numpy()
    n_ep = sd.size
    mid_lo, mid_hi = claim.get("mid_window", (0.4, 0.6))
    late = float(claim.get("late_fraction", 0.1))
    mid = sd[int(mid_lo * n_ep):int(mid_hi * n_ep)]
    end = sd[int((1 - late) * n_ep):]
    mid, end = mid[np.isfinite(mid)], end[np.isfinite(end)]
    if mid.size < 2 or end.size < 2:
        raise NotTestedError(f"too few episodes ({n_ep}) for the mid and late windows")
    res = scipy.stats.mannwhitneyu(end, mid, alternative=direction)
    opp = scipy.stats.mannwhitneyu(end, mid, alternative=_opposite(direction))
    eff, lo, hi = stats.a12_bootstrap_ci(end, mid, ctx.rng(claim["id"], task), ctx.n_boot)
    detail = (
        f"Across-seed SD of {claim['metric']} per episode ({mat.shape[0]} seeds): median "
        f"{_fmt(float(np.median(mid)))} in the mid-training window (episodes "
        f"{int(mid_lo * n_ep)}-{int(mid_hi * n_ep) - 1}) vs {_fmt(float(np.median(end)))} in the "
        f"last {end.size} episodes; one-sided Mann-Whitney p = {_fmt(float(res.pvalue), 2)} "
        "(episodes are autocorrelated, so this p-value is optimistic)."
    )
    return Outcome(float(res.statistic), float(res.pvalue), float(opp.pvalue), eff, lo, hi,
                   "A12 P(late SD > mid SD)", detail)


TESTS: dict[str, Callable[..., Outcome]] = {
    "variability_shrinks": _test_variability_shrinks,
    "paired_per_n": _test_paired_per_n,
    "trend_over_n": _test_trend_over_n,
    "near_zero_per_n": _test_near_zero_per_n,
    "hinge": _test_hinge,
    "learning_onset": _test_learning_onset,
    "trend_over_episodes": _test_trend_over_episodes,
    "slope_vs_variants": _test_slope_vs_variants,
}


# --------------------------------------------------------------------------- driver


def evaluate_claims(
    claims: list[dict[str, Any]] | Mapping[str, Any] | str | Path,
    tables: Mapping[str, pd.DataFrame],
    seed: int,
    n_boot: int = 2000,
    n_train: int | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Evaluate every claim on every task it names.

    Args:
        claims: Claims as returned by :func:`load_claims`, a parsed claims
            document, or the path of ``claims.yaml``.
        tables: ``{"train": df, "eval": df}`` with the swarmscale column contract;
            a missing table makes its claims "not tested".
        seed: Bootstrap seed (``config["report"]["seed"]``).
        n_boot: Bootstrap replicates.
        n_train: Training swarm size; default from the ``n_train`` column, else 10.

    Returns:
        ``(summary, detail)``: one row per (claim, task) with
        :data:`SUMMARY_COLUMNS`, and one row per (claim, task, N or reference)
        with :data:`DETAIL_COLUMNS`.

    """
    if isinstance(claims, (str, Path)):
        claims = load_claims(claims)
    elif isinstance(claims, Mapping):
        claims = normalise_claims(claims)
    ctx = Context(int(seed), int(n_boot), int(n_train) if n_train else _n_train(tables))
    records, details, outcomes = [], [], []
    for claim in claims:
        for task in claim["tasks"]:
            rec = dict(claim_id=claim["id"], task=task, claim=claim["text"], test=claim["test"],
                       metric=claim["metric"], variant=claim.get("variant", "dgql"),
                       alpha=claim["alpha"], source=str(claim.get("source", "")))
            try:
                out = TESTS[claim["test"]](claim, task, tables, ctx)
            except NotTestedError as exc:
                logger.info("claim %s (%s) not tested: %s", claim["id"], task, exc)
                out = None
                rec.update(detail=f"Not tested: {exc}.")
            except (ValueError, np.linalg.LinAlgError) as exc:  # degenerate data, not a crash
                logger.warning("claim %s (%s) failed on this data: %s", claim["id"], task, exc)
                out = None
                rec.update(detail=f"Not tested: the test failed on this data ({exc}).")
            outcomes.append(out)
            records.append(rec)
            if out is not None:
                for r in out.rows:
                    details.append(dict(claim_id=claim["id"], task=task, **r))
    p_c = np.array([o.p_claim if o else np.nan for o in outcomes], float)
    p_o = np.array([o.p_opposite if o else np.nan for o in outcomes], float)
    adj_c, _ = stats.holm(p_c)
    adj_o, _ = stats.holm(p_o)
    for rec, out, pa, po in zip(records, outcomes, adj_c, adj_o, strict=True):
        if out is None:
            rec.update(statistic=np.nan, p_value=np.nan, p_adjusted=np.nan, effect=np.nan,
                       effect_ci_low=np.nan, effect_ci_high=np.nan, effect_name="",
                       verdict="not tested")
            continue
        alpha = rec["alpha"]
        if np.isfinite(pa) and pa < alpha:
            verdict = "reproduced"
        elif (np.isfinite(po) and po < alpha) or out.failed:
            verdict = "not reproduced"
        else:
            verdict = "inconclusive"
        rec.update(statistic=out.statistic, p_value=out.p_claim, p_adjusted=pa,
                   effect=out.effect, effect_ci_low=out.ci_low, effect_ci_high=out.ci_high,
                   effect_name=out.effect_name, verdict=verdict,
                   detail=f"{out.detail} Holm-adjusted across claims: p = {_fmt(pa, 2)}.")
    summary = pd.DataFrame(records).reindex(columns=SUMMARY_COLUMNS)
    for col in ("statistic", "p_value", "p_adjusted", "effect", "effect_ci_low",
                "effect_ci_high", "alpha"):
        summary[col] = summary[col].astype(float)
    detail = pd.DataFrame(details).reindex(columns=DETAIL_COLUMNS)
    detail["n_agents"] = detail["n_agents"].astype("Int64")
    return summary, detail


def write_claims(
    claims_path: str | Path,
    tables: Mapping[str, pd.DataFrame],
    out_parquet: str | Path,
    seed: int,
    n_boot: int,
    detail_parquet: str | Path | None = None,
    metadata: Mapping[str, str] | None = None,
) -> pd.DataFrame:
    """Evaluate ``claims_path`` on ``tables`` and write ``claims.parquet`` (and the detail).

    Args:
        claims_path: Path of ``claims.yaml``.
        tables: ``{"train": df, "eval": df}``.
        out_parquet: Output path of the summary (``results/stats/claims.parquet``).
        seed: Bootstrap seed.
        n_boot: Bootstrap replicates.
        detail_parquet: Optional output path of the per-N detail table.
        metadata: Key-value metadata stored in the Parquet files, e.g.
            :func:`swarmscale.io.provenance` of the run config.

    Returns:
        The summary table.

    """
    from swarmscale.io import write_parquet

    summary, detail = evaluate_claims(claims_path, tables, seed=seed, n_boot=n_boot)
    meta = dict(metadata or {})
    meta["swarmscale.bootstrap_seed"] = str(seed)
    meta["swarmscale.n_boot"] = str(n_boot)
    write_parquet(summary, out_parquet, meta)
    if detail_parquet is not None:
        write_parquet(detail, detail_parquet, meta)
    counts = summary["verdict"].value_counts().to_dict()
    logger.info("wrote %s: %s", out_parquet, counts)
    return summary
