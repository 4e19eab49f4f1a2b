"""Statistics for the claims and figures: thin, tested wrappers over scipy/statsmodels.

Every function states its array contract on the first line of its docstring.
Every resampling function takes an explicit :class:`numpy.random.Generator`;
nothing here touches numpy's global RNG, so a fixed seed gives bit-identical
confidence intervals. rliable is deliberately not used (it does not import
under pandas 3); its interquartile mean and stratified bootstrap are
re-implemented here in a few lines.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.stats
from statsmodels.stats.multitest import multipletests

logger = logging.getLogger(__name__)

__all__ = [
    "TestResult",
    "HingeResult",
    "check_scores",
    "page_trend",
    "spearman",
    "spearman_cluster_bootstrap",
    "hinge_mixedlm",
    "holm",
    "holm_statsmodels",
    "a12",
    "a12_bootstrap_ci",
    "iqm",
    "iqm_bootstrap_ci",
    "mean_bootstrap_ci",
    "median_bootstrap_ci",
    "wilcoxon_paired",
    "one_sample_mean_test",
    "learning_onset",
    "learning_onsets",
    "ALTERNATIVES",
]

ALTERNATIVES = ("two-sided", "less", "greater")


@dataclass(frozen=True)
class TestResult:
    """Outcome of one hypothesis test.

    Attributes:
        statistic: The test statistic (Page's L, Spearman's rho, Wilcoxon's W, ...).
        p_value: The p-value under the stated alternative.
        alternative: ``"two-sided"``, ``"less"`` or ``"greater"``.
        n: Number of independent units the test used (blocks, pairs, seeds).

    """

    __test__ = False  # not a pytest class

    statistic: float
    p_value: float
    alternative: str
    n: int


@dataclass(frozen=True)
class HingeResult:
    """Fixed-knot hinge model ``y ~ n + max(0, n - knot)`` with a random intercept.

    Attributes:
        slope: Slope of ``y`` in ``n`` below the knot.
        hinge_slope: Change of slope beyond the knot (the acceleration).
        hinge_se: Standard error of ``hinge_slope``.
        p_greater: One-sided p-value for ``hinge_slope > 0`` (Wald z).
        p_less: One-sided p-value for ``hinge_slope < 0`` (Wald z).
        p_two_sided: Two-sided p-value for ``hinge_slope != 0``.
        knot: The knot.
        n_groups: Number of groups (seeds).
        n_obs: Number of observations.
        converged: Whether the MixedLM optimiser reported convergence.

    """

    slope: float
    hinge_slope: float
    hinge_se: float
    p_greater: float
    p_less: float
    p_two_sided: float
    knot: float
    n_groups: int
    n_obs: int
    converged: bool

    def ci(self, level: float = 0.95) -> tuple[float, float]:
        """Wald confidence interval of the hinge slope at ``level``."""
        z = scipy.stats.norm.ppf(0.5 + level / 2)
        return self.hinge_slope - z * self.hinge_se, self.hinge_slope + z * self.hinge_se


# --------------------------------------------------------------------------- checks


def seed_episode_matrix(df: pd.DataFrame, metric: str) -> np.ndarray:
    """df: rows of one (task, variant, N) of the eval table -> array (n_seeds, n_episodes).

    The adapter from the evaluation table to this module's score-array
    contract: one row per training seed, one column per evaluation episode,
    NaN where a seed lacks an episode.
    """
    mat = df.pivot_table(index="seed", columns="episode", values=metric, aggfunc="mean")
    return mat.to_numpy(float)


def check_scores(scores: np.ndarray, name: str = "scores", min_rows: int = 1,
                 min_cols: int = 1) -> np.ndarray:
    """scores: array (n_rows, n_cols); returns it as float64 after checking the shape.

    Args:
        scores: Anything ``numpy.asarray`` turns into a 2-D array.
        name: Name used in error messages.
        min_rows: Minimum number of rows.
        min_cols: Minimum number of columns.

    Returns:
        The array as ``float64``.

    Raises:
        ValueError: If the array is not 2-D or too small.

    """
    arr = np.asarray(scores, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D array (n_seeds, n_cols), got shape {arr.shape}")
    if arr.shape[0] < min_rows or arr.shape[1] < min_cols:
        raise ValueError(
            f"{name}: need at least {min_rows} rows and {min_cols} columns, got shape {arr.shape}"
        )
    return arr


def _check_1d(x: np.ndarray, name: str, min_len: int = 1) -> np.ndarray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {arr.shape}")
    if arr.size < min_len:
        raise ValueError(f"{name}: need at least {min_len} values, got {arr.size}")
    return arr


def _check_alternative(alternative: str) -> None:
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative: expected one of {ALTERNATIVES}, got {alternative!r}")


def _check_boot(n_boot: int, level: float) -> None:
    if int(n_boot) < 1:
        raise ValueError(f"n_boot: must be >= 1, got {n_boot}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level: must be in (0, 1), got {level}")


def _percentile_ci(samples: np.ndarray, level: float) -> tuple[float, float]:
    samples = samples[np.isfinite(samples)]
    if samples.size == 0:
        return float("nan"), float("nan")
    lo, hi = np.quantile(samples, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


# --------------------------------------------------------------------------- trend tests


def page_trend(scores: np.ndarray, increasing: bool = True) -> TestResult:
    """scores: array (n_seeds, n_sizes), seeds are blocks, sizes in ascending order.

    Page's L test (``scipy.stats.page_trend_test``) for an ordered alternative
    across the columns: the default alternative is that scores increase from
    the first column to the last; ``increasing=False`` tests a decrease. The
    test is one-sided by construction.

    Args:
        scores: One row per seed (block), one column per swarm size (treatment),
            columns sorted by size. Rows with any NaN are dropped.
        increasing: Direction of the predicted trend.

    Returns:
        Page's L and its one-sided p-value; ``n`` is the number of complete blocks.

    Raises:
        ValueError: On a bad shape, fewer than 2 complete blocks or 3 columns.

    """
    arr = check_scores(scores, min_cols=3)
    arr = arr[np.all(np.isfinite(arr), axis=1)]
    if arr.shape[0] < 2:
        raise ValueError("scores: Page's test needs at least 2 complete rows (seeds)")
    data = arr if increasing else arr[:, ::-1]
    res = scipy.stats.page_trend_test(data)
    return TestResult(float(res.statistic), float(res.pvalue),
                      "greater" if increasing else "less", int(arr.shape[0]))


def spearman(x: np.ndarray, y: np.ndarray, alternative: str = "two-sided") -> TestResult:
    """x, y: arrays (n,), paired observations; Spearman's rho (``scipy.stats.spearmanr``).

    Args:
        x: First variable.
        y: Second variable, same length.
        alternative: ``"two-sided"``, ``"greater"`` (rho > 0) or ``"less"``.

    Returns:
        rho and its p-value. Note the p-value assumes independent pairs; for
        curves over N use :func:`spearman_cluster_bootstrap` for the CI.

    """
    _check_alternative(alternative)
    x = _check_1d(x, "x", 3)
    y = _check_1d(y, "y", 3)
    if x.shape != y.shape:
        raise ValueError(f"x and y: lengths differ ({x.size} vs {y.size})")
    res = scipy.stats.spearmanr(x, y, alternative=alternative)
    return TestResult(float(res.statistic), float(res.pvalue), alternative, int(x.size))


def _pooled_rho(sizes: np.ndarray, scores: np.ndarray) -> float:
    xs = np.broadcast_to(sizes, scores.shape).ravel()
    ys = scores.ravel()
    ok = np.isfinite(ys)
    if ok.sum() < 3 or np.ptp(ys[ok]) == 0 or np.ptp(xs[ok]) == 0:
        return float("nan")
    return float(scipy.stats.spearmanr(xs[ok], ys[ok]).statistic)


def spearman_cluster_bootstrap(
    scores: np.ndarray,
    sizes: np.ndarray,
    rng: np.random.Generator,
    n_boot: int = 2000,
    level: float = 0.95,
) -> tuple[float, float, float]:
    """scores: array (n_seeds, n_sizes), sizes: array (n_sizes,); pooled rho and its CI.

    Spearman's rho between swarm size and score over all (seed, size) points,
    with a seed-level cluster bootstrap: whole seeds are drawn with
    replacement, so each seed's curve over N stays intact, and the percentile
    interval of the resampled rho is returned.

    Args:
        scores: One row per seed, one column per size. NaN cells are ignored.
        sizes: The swarm size of each column.
        rng: Source of randomness (the only one used).
        n_boot: Bootstrap replicates.
        level: Confidence level.

    Returns:
        ``(rho, ci_low, ci_high)``.

    """
    arr = check_scores(scores, min_rows=2, min_cols=2)
    sizes = _check_1d(sizes, "sizes")
    if sizes.size != arr.shape[1]:
        raise ValueError(
            f"sizes: expected {arr.shape[1]} values (one per column), got {sizes.size}"
        )
    _check_boot(n_boot, level)
    rho = _pooled_rho(sizes, arr)
    n_seeds = arr.shape[0]
    idx = rng.integers(0, n_seeds, size=(int(n_boot), n_seeds))
    if np.all(np.isfinite(arr)):
        boot = _rowwise_spearman(np.broadcast_to(sizes, arr.shape)[idx].reshape(len(idx), -1),
                                 arr[idx].reshape(len(idx), -1))
    else:
        boot = np.array([_pooled_rho(sizes, arr[row]) for row in idx])
    lo, hi = _percentile_ci(boot, level)
    return rho, lo, hi


def _rowwise_spearman(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """x, y: arrays (n_rows, n); Spearman's rho of each row pair (Pearson of average ranks)."""
    rx = scipy.stats.rankdata(x, axis=1)
    ry = scipy.stats.rankdata(y, axis=1)
    rx = rx - rx.mean(axis=1, keepdims=True)
    ry = ry - ry.mean(axis=1, keepdims=True)
    den = np.sqrt((rx * rx).sum(axis=1) * (ry * ry).sum(axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, (rx * ry).sum(axis=1) / den, np.nan)


def hinge_mixedlm(
    y: np.ndarray, n: np.ndarray, groups: np.ndarray, knot: float
) -> HingeResult:
    """y, n, groups: arrays (n_obs,); fits ``y ~ n + max(0, n - knot) + (1 | group)``.

    A linear mixed model (``statsmodels`` ``smf.mixedlm``, REML) with a fixed
    knot and a random intercept per group (seed). The coefficient of the hinge
    term is the change in slope beyond the knot; its Wald z gives the p-values.

    Args:
        y: Response (e.g. per-seed mean terminal distance at a size).
        n: Swarm size of each observation.
        groups: Group label (seed) of each observation.
        knot: Fixed knot (e.g. 2 x N_train = 20).

    Returns:
        The fitted slopes, SE and p-values.

    Raises:
        ValueError: On length mismatch, fewer than 2 groups, or no sizes on
            both sides of the knot.

    """
    import statsmodels.formula.api as smf

    y = _check_1d(y, "y", 4)
    n = _check_1d(n, "n", 4)
    g = np.asarray(groups)
    if not (y.size == n.size == g.size):
        raise ValueError(f"y, n, groups: lengths differ ({y.size}, {n.size}, {g.size})")
    ok = np.isfinite(y) & np.isfinite(n)
    df = pd.DataFrame({"y": y[ok], "n": n[ok], "group": g[ok]})
    df["hinge"] = np.maximum(0.0, df["n"] - float(knot))
    if df["group"].nunique() < 2:
        raise ValueError("groups: the hinge MixedLM needs at least 2 groups (seeds)")
    if (df["n"] <= knot).sum() == 0 or df["n"].gt(knot).sum() == 0 or df["n"].nunique() < 3:
        raise ValueError(f"n: need at least 3 distinct sizes with some on each side of knot {knot}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = smf.mixedlm("y ~ n + hinge", df, groups=df["group"])
        fit = model.fit(reml=True)
    b = float(fit.params["hinge"])
    se = float(fit.bse["hinge"])
    if not np.isfinite(se) or se <= 0:
        p_g = p_l = p_2 = float("nan")
    else:
        z = b / se
        p_g = float(scipy.stats.norm.sf(z))
        p_l = float(scipy.stats.norm.cdf(z))
        p_2 = float(2 * scipy.stats.norm.sf(abs(z)))
    return HingeResult(
        slope=float(fit.params["n"]), hinge_slope=b, hinge_se=se, p_greater=p_g, p_less=p_l,
        p_two_sided=p_2, knot=float(knot), n_groups=int(df["group"].nunique()),
        n_obs=int(len(df)), converged=bool(getattr(fit, "converged", True)),
    )


# --------------------------------------------------------------------------- multiplicity


def holm(p_values: np.ndarray, alpha: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """p_values: array (m,); Holm step-down adjustment, as ``multipletests(method="holm")``.

    The arithmetic is statsmodels' own (``p_(i) * (m - i + 1)``, running
    maximum, capped at 1) written out here because ``multipletests``' Holm
    branch calls ``gc.collect()`` on every call (0.1-0.2 s each with a large
    heap, and the claims run it once per claim); a test checks the two agree.
    NaN entries are left out of the family and come back as NaN / not rejected.

    Args:
        p_values: Raw p-values of one family.
        alpha: Family-wise error rate.

    Returns:
        ``(p_adjusted, reject)`` arrays of shape (m,).
    """
    p = _check_1d(p_values, "p_values", 0)
    adj = np.full(p.shape, np.nan)
    reject = np.zeros(p.shape, dtype=bool)
    ok = np.flatnonzero(np.isfinite(p))
    if ok.size:
        order = ok[np.argsort(p[ok], kind="mergesort")]
        m = order.size
        stepped = np.maximum.accumulate(p[order] * np.arange(m, 0, -1))
        adj[order] = np.minimum(stepped, 1.0)
        reject[order] = adj[order] <= alpha
    return adj, reject


def holm_statsmodels(p_values: np.ndarray, alpha: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """p_values: array (m,) of finite values; ``multipletests(method="holm")`` itself.

    Args:
        p_values: Raw p-values.
        alpha: Family-wise error rate.

    Returns:
        ``(p_adjusted, reject)``.
    """
    reject, padj, _, _ = multipletests(_check_1d(p_values, "p_values"), alpha=alpha,
                                       method="holm")
    return padj, reject


# --------------------------------------------------------------------------- effect sizes


def a12(x: np.ndarray, y: np.ndarray) -> float:
    """x: array (n,), y: array (m,); Vargha-Delaney A12 = P(X > Y) + 0.5 P(X = Y).

    Args:
        x: Sample of the first group.
        y: Sample of the second group.

    Returns:
        A12 in [0, 1]; 0.5 means no stochastic difference.

    """
    x = _check_1d(x, "x")
    y = _check_1d(y, "y")
    diff = x[:, None] - y[None, :]
    return float(((diff > 0).sum() + 0.5 * (diff == 0).sum()) / diff.size)


def a12_bootstrap_ci(
    x: np.ndarray,
    y: np.ndarray,
    rng: np.random.Generator,
    n_boot: int = 2000,
    level: float = 0.95,
    paired: bool = False,
) -> tuple[float, float, float]:
    """x: array (n,), y: array (m,) (m == n if paired); A12 and its percentile bootstrap CI.

    Args:
        x: First sample.
        y: Second sample.
        rng: Source of randomness.
        n_boot: Bootstrap replicates.
        level: Confidence level.
        paired: Resample pairs (same index in x and y) instead of each sample
            independently.

    Returns:
        ``(a12, ci_low, ci_high)``.

    """
    x = _check_1d(x, "x")
    y = _check_1d(y, "y")
    _check_boot(n_boot, level)
    if paired and x.size != y.size:
        raise ValueError(f"x and y: paired samples need equal lengths ({x.size} vs {y.size})")
    est = a12(x, y)
    ix = rng.integers(0, x.size, size=(int(n_boot), x.size))
    iy = ix if paired else rng.integers(0, y.size, size=(int(n_boot), y.size))
    boot = np.empty(int(n_boot))
    chunk = max(1, 2_000_000 // (x.size * y.size))  # bound memory of the (b, n, m) block
    for start in range(0, int(n_boot), chunk):
        sl = slice(start, start + chunk)
        diff = x[ix[sl]][:, :, None] - y[iy[sl]][:, None, :]
        boot[sl] = ((diff > 0).sum(axis=(1, 2)) + 0.5 * (diff == 0).sum(axis=(1, 2))) / (
            x.size * y.size)
    lo, hi = _percentile_ci(boot, level)
    return est, lo, hi


def iqm(x: np.ndarray) -> float:
    """x: array of any shape; interquartile mean (25% trimmed mean of the flattened finite values).

    Matches rliable's ``metrics.aggregate_iqm`` (``scipy.stats.trim_mean`` with
    ``proportiontocut=0.25`` over all values).

    Args:
        x: Scores; NaN values are ignored.

    Returns:
        The IQM, or NaN if there is no finite value.

    """
    v = np.asarray(x, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan")
    return float(scipy.stats.trim_mean(v, proportiontocut=0.25))


def iqm_bootstrap_ci(
    scores: np.ndarray,
    rng: np.random.Generator,
    n_boot: int = 2000,
    level: float = 0.95,
) -> tuple[float, float, float]:
    """scores: array (n_seeds, n_episodes) (NaN-padded if ragged); IQM with a seed-level CI.

    The bootstrap draws whole seeds (rows) with replacement and recomputes the
    IQM over all of their episodes: episodes of one seed are not independent
    draws, seeds are. Called once per (task, variant, N) cell, this is rliable's
    stratified bootstrap with the cell as the stratum.

    Args:
        scores: One row per training seed, one column per evaluation episode.
        rng: Source of randomness.
        n_boot: Bootstrap replicates.
        level: Confidence level.

    Returns:
        ``(iqm, ci_low, ci_high)``; with a single seed the CI is degenerate.

    """
    arr = check_scores(scores)
    _check_boot(n_boot, level)
    est = iqm(arr)
    n_seeds = arr.shape[0]
    idx = rng.integers(0, n_seeds, size=(int(n_boot), n_seeds))
    if np.all(np.isfinite(arr)):  # vectorised: same values as the loop below
        boot = scipy.stats.trim_mean(arr[idx].reshape(len(idx), -1), 0.25, axis=1)
    else:
        boot = np.array([iqm(arr[row]) for row in idx])
    lo, hi = _percentile_ci(boot, level)
    return est, lo, hi


def mean_bootstrap_ci(
    values: np.ndarray, rng: np.random.Generator, n_boot: int = 2000, level: float = 0.95
) -> tuple[float, float, float]:
    """values: array (n,) or (n_seeds, n_cols); mean with a percentile CI resampling rows.

    Args:
        values: 1-D sample, or 2-D with one row per seed (whole rows resampled,
            column-wise means then averaged: the band of a learning curve).
        rng: Source of randomness.
        n_boot: Bootstrap replicates.
        level: Confidence level.

    Returns:
        ``(mean, ci_low, ci_high)`` for 1-D input; for 2-D input three arrays
        of shape (n_cols,).

    """
    _check_boot(n_boot, level)
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 1:
        arr = arr[np.isfinite(arr)]
        if arr.size == 0:
            return float("nan"), float("nan"), float("nan")
        idx = rng.integers(0, arr.size, size=(int(n_boot), arr.size))
        boot = arr[idx].mean(axis=1)
        lo, hi = _percentile_ci(boot, level)
        return float(arr.mean()), lo, hi
    arr = check_scores(arr, "values")
    idx = rng.integers(0, arr.shape[0], size=(int(n_boot), arr.shape[0]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        boot = np.nanmean(arr[idx], axis=1)  # (n_boot, n_cols)
        mean = np.nanmean(arr, axis=0)
        lo = np.nanquantile(boot, (1 - level) / 2, axis=0)
        hi = np.nanquantile(boot, (1 + level) / 2, axis=0)
    return mean, lo, hi


def median_bootstrap_ci(
    values: np.ndarray, rng: np.random.Generator, n_boot: int = 2000, level: float = 0.95
) -> tuple[float, float, float]:
    """values: array (n,); median with a percentile bootstrap CI (NaN values dropped).

    Args:
        values: Sample (e.g. one learning-onset episode per seed).
        rng: Source of randomness.
        n_boot: Bootstrap replicates.
        level: Confidence level.

    Returns:
        ``(median, ci_low, ci_high)``.

    """
    _check_boot(n_boot, level)
    v = _check_1d(values, "values", 0)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan"), float("nan"), float("nan")
    idx = rng.integers(0, v.size, size=(int(n_boot), v.size))
    lo, hi = _percentile_ci(np.median(v[idx], axis=1), level)
    return float(np.median(v)), lo, hi


# --------------------------------------------------------------------------- paired tests


def wilcoxon_paired(
    x: np.ndarray, y: np.ndarray, alternative: str = "two-sided"
) -> TestResult:
    """x, y: arrays (n,), paired (same episode); Wilcoxon signed-rank on x - y.

    ``alternative="less"`` tests that x tends to be smaller than y. Pairs with a
    NaN are dropped; if every difference is zero the p-value is 1 (no evidence
    either way) rather than scipy's error.

    Args:
        x: First member of each pair.
        y: Second member of each pair.
        alternative: ``"two-sided"``, ``"less"`` or ``"greater"``.

    Returns:
        W and its p-value; ``n`` is the number of pairs used.

    """
    _check_alternative(alternative)
    x = _check_1d(x, "x")
    y = _check_1d(y, "y")
    if x.shape != y.shape:
        raise ValueError(f"x and y: paired samples need equal lengths ({x.size} vs {y.size})")
    ok = np.isfinite(x) & np.isfinite(y)
    d = x[ok] - y[ok]
    if d.size == 0:
        return TestResult(float("nan"), float("nan"), alternative, 0)
    if np.all(d == 0):
        return TestResult(0.0, 1.0, alternative, int(d.size))
    res = scipy.stats.wilcoxon(d, alternative=alternative, zero_method="wilcox")
    return TestResult(float(res.statistic), float(res.pvalue), alternative, int(d.size))


def one_sample_mean_test(
    values: np.ndarray, threshold: float, alternative: str = "less"
) -> TestResult:
    """values: array (n,); one-sample t-test of mean(values) against ``threshold``.

    ``alternative="less"`` tests mean < threshold. With zero variance the
    answer is exact: p = 0 if the constant lies on the alternative's side of
    the threshold, else 1.

    Args:
        values: Sample (e.g. per-episode collision counts).
        threshold: The value under the null hypothesis.
        alternative: ``"two-sided"``, ``"less"`` or ``"greater"``.

    Returns:
        t and its p-value.

    """
    _check_alternative(alternative)
    v = _check_1d(values, "values", 0)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return TestResult(float("nan"), float("nan"), alternative, 0)
    if v.size == 1 or np.ptp(v) == 0:
        m = float(v.mean())
        side = {"less": m < threshold, "greater": m > threshold, "two-sided": m != threshold}
        stat = float(np.sign(m - threshold) * np.inf) if m != threshold else 0.0
        return TestResult(stat, 0.0 if side[alternative] else 1.0, alternative, int(v.size))
    res = scipy.stats.ttest_1samp(v, threshold, alternative=alternative)
    return TestResult(float(res.statistic), float(res.pvalue), alternative, int(v.size))


# --------------------------------------------------------------------------- learning onset


def learning_onset(curve: np.ndarray, window: int = 20) -> float:
    """curve: array (n_episodes,), one seed's return per episode; the onset episode or NaN.

    Definition: ``s`` is the trailing moving average of the return over
    ``window`` episodes (``s[t]`` averages episodes ``t - window + 1 .. t``,
    defined from ``t = window - 1``). The initial level is ``s[window - 1]``
    (the first ``window`` episodes), the final level is ``s[-1]`` (the last
    ``window`` episodes) and the midpoint is their mean. The onset is the first
    episode ``t`` from which ``s`` stays at or above the midpoint until the end
    of training: "after this episode the smoothed return never falls back to
    halfway". If the final level does not exceed the initial level, nothing
    was learned and the onset is NaN.

    Args:
        curve: Collective return per training episode (episode order).
        window: Smoothing window in episodes (>= 1, <= n_episodes).

    Returns:
        The 0-based onset episode as a float, or NaN.

    """
    r = _check_1d(curve, "curve", 2)
    window = int(window)
    if window < 1 or window > r.size:
        raise ValueError(f"window: must be in [1, {r.size}], got {window}")
    r = pd.Series(r).interpolate(limit_direction="both").to_numpy()
    if not np.all(np.isfinite(r)):
        return float("nan")
    s = np.convolve(r, np.ones(window) / window, mode="valid")  # s[j] ends at episode j+window-1
    initial, final = s[0], s[-1]
    if not final > initial:
        return float("nan")
    mid = 0.5 * (initial + final)
    below = np.nonzero(s < mid)[0]
    j = 0 if below.size == 0 else int(below[-1]) + 1
    return float(j + window - 1)


def learning_onsets(curves: np.ndarray, window: int = 20) -> np.ndarray:
    """curves: array (n_seeds, n_episodes); :func:`learning_onset` per row, shape (n_seeds,).

    Args:
        curves: One learning curve per seed.
        window: Smoothing window in episodes.

    Returns:
        Onset episode per seed (NaN where nothing was learned).

    """
    arr = check_scores(curves, "curves", min_cols=2)
    return np.array([learning_onset(row, window) for row in arr])
