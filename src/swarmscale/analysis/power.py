"""Power planning: the seeds a claim needs to detect its smallest effect worth detecting.

A planning figure is computed at an effect *stated before seeing the data*
(``min_effect`` of each claim in ``config/claims.yaml``, with its reason),
never at the observed effect (power at the observed effect only restates the
p-value). The variance comes from the study itself:

* crossed contrasts (per-N means, slopes, hinges, two-sample differences):
  :meth:`swarmscale.analysis.stats.CrossedResult.seeds_needed`, which scales
  each group's seed part to S seeds and keeps the episode and shared-N parts;
* tests on one number per seed (exact sign tests): the per-seed values are
  taken to spread as observed (robust SD, :func:`robust_spread`) around the
  stated effect, so a seed lands on the claim's side with probability
  ``q = Phi(effect / spread)`` (:func:`shift_probability`), and the exact
  binomial power of the sign test at that q gives the seeds
  (:func:`sign_test_seeds_for_power`).

Pure scipy, nothing random.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.stats

from swarmscale.analysis.robust import MAD_SCALE

__all__ = ["sign_test_critical", "sign_test_power", "sign_test_seeds_for_power",
           "robust_spread", "shift_probability", "equivalence_sign_seeds"]

POWER = 0.8
"""The power every planning figure aims at."""


def sign_test_critical(n: int, alpha: float) -> int | None:
    """The smallest count k with ``P(Binom(n, 1/2) >= k) <= alpha`` (None: none exists)."""
    if n < 1:
        return None
    sf = scipy.stats.binom.sf(np.arange(n + 1) - 1, n, 0.5)  # P(X >= k), k = 0..n
    ok = np.flatnonzero(sf <= alpha)
    return int(ok[0]) if ok.size else None


def sign_test_power(n: int, q: float, alpha: float) -> float:
    """Exact power of the one-sided sign test on n units when each is positive w.p. q."""
    k = sign_test_critical(n, alpha)
    if k is None:
        return 0.0
    return float(scipy.stats.binom.sf(k - 1, n, q))


def sign_test_seeds_for_power(q: float, alpha: float, power: float = POWER,
                              max_n: int = 1000) -> int | None:
    """The fewest units whose sign test has ``power`` at ``alpha`` when P(positive) = q.

    Returns None when no n up to ``max_n`` reaches it (q too close to 1/2).
    """
    if not 0 < alpha < 1:
        raise ValueError(f"alpha: must be in (0, 1), got {alpha}")
    if q <= 0.5:
        return None
    for n in range(1, max_n + 1):
        if sign_test_power(n, q, alpha) >= power:
            return n
    return None


def robust_spread(x: np.ndarray) -> float:
    """x: array (n,); ``MAD_SCALE * MAD`` of the finite values, the SD when the MAD is 0."""
    v = np.asarray(x, float)
    v = v[np.isfinite(v)]
    if v.size < 2:
        return float("nan")
    mad = float(np.median(np.abs(v - np.median(v))))
    return MAD_SCALE * mad if mad > 0 else float(np.std(v, ddof=1))


def shift_probability(effect: float, spread: float) -> float:
    """P(a unit lies on the effect's side of 0) for values ~ N(|effect|, spread^2)."""
    if not np.isfinite(spread):
        return float("nan")
    if spread <= 0:
        return 1.0 if effect != 0 else 0.5
    return float(scipy.stats.norm.cdf(abs(effect) / spread))


def equivalence_sign_seeds(distance_low: float, distance_high: float, spread: float,
                           alpha: float, power: float = POWER, max_n: int = 1000) -> int | None:
    """Seeds for two sign tests (TOST on a median) when the truth sits inside a band.

    The true median lies ``distance_low`` above the band's lower edge and
    ``distance_high`` below its upper edge; per-seed values spread as
    ``spread``. Both one-sided sign tests must reject; their joint power is at
    least ``P_low + P_high - 1`` (Bonferroni), which is what is planned for.
    """
    if min(distance_low, distance_high) <= 0:
        return None
    q_lo = shift_probability(distance_low, spread)
    q_hi = shift_probability(distance_high, spread)
    if not (math.isfinite(q_lo) and math.isfinite(q_hi)):
        return None
    for n in range(1, max_n + 1):
        if sign_test_power(n, q_lo, alpha) + sign_test_power(n, q_hi, alpha) - 1 >= power:
            return n
    return None
