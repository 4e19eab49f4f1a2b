"""Robust companions of the claim tests, and the screen for diverged seeds.

Every claim row carries a second test of the same question that one seed
cannot decide by its size alone (the claims layer puts it beside the main
test, never in its place):

* one group (a policy, or a per-episode difference of two policies run by
  the same seeds): one number per seed (its mean, slope or hinge over the
  shared episodes) and the exact sign test of their median
  (:func:`sign_companion`), with the distribution-free interval;
* two groups of independent seeds (a learned variant against dgql): the
  exact Mann-Whitney test of the per-seed numbers with the Hodges-Lehmann
  shift and its exact interval (:func:`rank_companion`).

:func:`diverged_seeds` flags seeds whose run diverged by a rule stated in
``config/claims.yaml`` (a modified z-score, Iglewicz and Hoaglin 1993);
:func:`difference_scale` is the robust point-to-point variability of a curve
that ``variability_shrinks`` compares between training windows.

Pure numpy/scipy over stated arrays, nothing random.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.stats

from swarmscale.analysis import stats

__all__ = [
    "RankResult", "sign_companion", "rank_companion", "mann_whitney_null", "hodges_lehmann_ci",
    "modified_z", "diverged_seeds", "difference_scale", "MAD_SCALE", "EXCLUDE_AT",
]

MAD_SCALE = 1.482602218505602
"""1 / Phi^-1(3/4): the MAD times this estimates the SD of normal data."""


@dataclass(frozen=True)
class RankResult:
    """A rank-based (or sign-based) test of one contrast, in both directions.

    Attributes:
        test: Its name in words, e.g. ``sign test over 8 seeds``.
        estimate: The median (one group) or the Hodges-Lehmann shift (two groups).
        ci_low, ci_high: The distribution-free interval at ``coverage``.
        coverage: Exact coverage of that interval (at least the level asked).
        p_greater, p_less: Exact one-sided p-values.
        n: Units of the tested group (and ``n_reference`` of the compared one).
        min_p: Smallest one-sided p the design can give.
    """

    test: str
    estimate: float
    ci_low: float
    ci_high: float
    coverage: float
    p_greater: float
    p_less: float
    n: int
    min_p: float
    n_reference: int | None = None

    def p_value(self, alternative: str) -> float:
        """One-sided p for ``greater`` / ``less``; ``two-sided`` doubles the smaller."""
        if alternative == "greater":
            return self.p_greater
        if alternative == "less":
            return self.p_less
        if alternative == "two-sided":
            return min(1.0, 2 * min(self.p_greater, self.p_less))
        raise ValueError(f"alternative: expected greater | less | two-sided, got {alternative!r}")


def sign_companion(values: np.ndarray, unit: str = "seeds", level: float = 0.95,
                   mu: float = 0.0) -> RankResult:
    """values: array (n,), one number per independent unit; exact sign test of median = mu.

    Args:
        values: Per-seed (or, for a deterministic policy, per-episode) values.
        unit: What one value is, for the test's name.
        level: Level of the order-statistic interval of the median.
        mu: The median under the null.

    Returns:
        The median with its exact interval and both one-sided sign-test p-values.
    """
    v = np.asarray(values, float)
    v = v[~np.isnan(v)]
    med, lo, hi, cover = stats.median_ci_exact(v, level)
    up = stats.sign_test(v, "greater", mu)
    down = stats.sign_test(v, "less", mu)
    return RankResult(f"sign test over {v.size} {unit}", med, lo, hi, cover, up.p_value,
                      down.p_value, int(v.size), stats.sign_test_floor(up.n))


def mann_whitney_null(m: int, n: int) -> np.ndarray:
    """The exact null distribution of the Mann-Whitney U for samples of m and n (no ties).

    Returns:
        Array (m n + 1,) of P(U = u), from the generating function
        ``prod_{i=1..m} (1 - q^{n+i}) / (1 - q^i)`` (the Gaussian binomial).
    """
    if m < 1 or n < 1:
        raise ValueError(f"m, n: need at least one value each, got {m}, {n}")
    poly = np.zeros(m * n + 1)
    poly[0] = 1.0
    for i in range(1, m + 1):
        num = np.zeros_like(poly)  # multiply by (1 - q^(n+i))
        num += poly
        num[n + i:] -= poly[:poly.size - n - i]
        out = np.zeros_like(poly)  # divide by (1 - q^i): running sum with stride i
        for u in range(poly.size):
            out[u] = num[u] + (out[u - i] if u >= i else 0.0)
        poly = out
    return poly / poly.sum()


def hodges_lehmann_ci(x: np.ndarray, y: np.ndarray, level: float = 0.95
                      ) -> tuple[float, float, float, float]:
    """x: array (m,), y: array (n,); Hodges-Lehmann shift x - y with its exact interval.

    The interval is ``[D_(k), D_(mn + 1 - k)]`` of the sorted pairwise
    differences, k the largest index whose coverage (from
    :func:`mann_whitney_null`) is at least ``level``; the inversion of the
    exact Mann-Whitney test. With too few values it is the range, and its
    coverage is returned.

    Returns:
        ``(shift, ci_low, ci_high, coverage)``.
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    d = np.sort((x[:, None] - y[None, :]).ravel())
    pmf = mann_whitney_null(x.size, y.size)
    cdf = np.cumsum(pmf)
    best_k, cover = 1, float(1 - 2 * pmf[0])
    for k in range(1, d.size // 2 + 1):
        cov = float(1 - 2 * cdf[k - 1])  # P(k <= U <= mn - k)
        if cov >= level:
            best_k, cover = k, cov
        else:
            break
    return float(np.median(d)), float(d[best_k - 1]), float(d[d.size - best_k]), cover


def rank_companion(a: np.ndarray, b: np.ndarray, level: float = 0.95) -> RankResult:
    """a: array (m,), b: array (n,), per-seed values of two independent groups; Mann-Whitney.

    Exact p-values (scipy's exact method; with ties, its permutation-free
    asymptotic form), the Hodges-Lehmann shift ``a - b`` and its exact interval.
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    if a.size < 1 or b.size < 1:
        raise ValueError("rank_companion: each group needs at least one value")
    method = "exact" if np.unique(np.concatenate([a, b])).size == a.size + b.size else "asymptotic"
    up = scipy.stats.mannwhitneyu(a, b, alternative="greater", method=method).pvalue
    down = scipy.stats.mannwhitneyu(a, b, alternative="less", method=method).pvalue
    shift, lo, hi, cover = hodges_lehmann_ci(a, b, level)
    floor = 1.0 / math.comb(a.size + b.size, a.size)
    return RankResult(f"Mann-Whitney over {a.size} vs {b.size} seeds", shift, lo, hi, cover,
                      float(up), float(down), int(a.size), floor, int(b.size))


def modified_z(x: np.ndarray) -> np.ndarray:
    """x: array (n,); the modified z-score ``(x - median) / (MAD_SCALE * MAD)`` of each value.

    Iglewicz and Hoaglin (1993) write it as ``0.6745 (x - median) / MAD``. When
    the MAD is 0 (more than half the values equal) the mean absolute deviation
    times 1.2533 takes its place (their recommendation); when that is 0 too,
    every score is 0.
    """
    v = np.asarray(x, float)
    med = np.median(v)
    mad = np.median(np.abs(v - med))
    if mad > 0:
        return (v - med) / (MAD_SCALE * mad)
    mean_ad = np.mean(np.abs(v - med))
    if mean_ad > 0:
        return (v - med) / (1.253314 * mean_ad)
    return np.zeros_like(v)


def diverged_seeds(values: np.ndarray, threshold: float = 3.5, min_gap: float = 0.0,
                   direction: str = "greater") -> np.ndarray:
    """values: array (n_seeds,), one number per seed; which seeds diverged.

    A seed is flagged when its modified z-score (:func:`modified_z`) exceeds
    ``threshold`` in ``direction`` *and* it lies at least ``min_gap`` from the
    median in that direction (so that seeds that all agree to a millimetre do
    not flag one that differs by two). Fewer than three seeds: nothing flagged
    (no robust centre to differ from).

    Returns:
        Boolean array (n_seeds,).
    """
    v = np.asarray(values, float)
    if direction not in ("greater", "less"):
        raise ValueError(f"direction: expected greater | less, got {direction!r}")
    if v.size < 3:
        return np.zeros(v.shape, bool)
    sign = 1.0 if direction == "greater" else -1.0
    z = sign * modified_z(v)
    gap = sign * (v - np.median(v))
    return (z > threshold) & (gap >= min_gap)


EXCLUDE_AT = 4.0
"""Second differences farther than this many robust SDs from their median are excluded."""


def difference_scale(y: np.ndarray) -> float:
    """y: array (n,), one curve in a window; the SD of its point-to-point noise.

    The SD of the curve's second differences, divided by sqrt(6) (their SD for
    white noise of SD sigma), after iteratively excluding the second
    differences that lie more than ``EXCLUDE_AT`` robust SDs (``MAD_SCALE``
    times their MAD) from their median. A drift or any ramp that is smooth at
    the spacing of the points cancels in second differences; a sharp step
    leaves two or three large ones, which the exclusion drops. So a learning
    step or a drift inside a window is not counted as variability: the SD
    around a straight line, which this replaces, counted a step in full (an
    onset inside the mid-training window then read "variability shrinks" 83% of
    the time; ``tests/analysis/test_calibration.py`` has the designs). NaN with
    fewer than 5 finite points.
    """
    v = np.asarray(y, float)
    v = v[np.isfinite(v)]
    if v.size < 5:
        return float("nan")
    d = np.diff(v, n=2)
    keep = np.ones(d.size, bool)
    for _ in range(10):
        med = np.median(d[keep])
        spread = MAD_SCALE * np.median(np.abs(d[keep] - med))
        new = np.abs(d - med) <= EXCLUDE_AT * spread if spread > 0 else np.ones(d.size, bool)
        if np.array_equal(new, keep) or new.sum() < 3:
            break
        keep = new
    return float(np.std(d[keep], ddof=1) / math.sqrt(6.0))
