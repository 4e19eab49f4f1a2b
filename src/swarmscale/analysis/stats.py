"""Statistics for the claims and figures: thin, tested functions over numpy/scipy.

Every function states its array contract on the first line of its docstring.
Every resampling function takes an explicit :class:`numpy.random.Generator`;
nothing here touches numpy's global RNG, so a fixed seed gives bit-identical
confidence intervals. rliable is deliberately not used (it does not import
under pandas 3); its interquartile mean and stratified bootstrap are
re-implemented here in a few lines.

The inference for learned policies treats **training seeds and evaluation
episodes as crossed random factors** (:func:`crossed_contrast`): episode e
starts from the same state for every seed, policy and swarm size, so an
effect shared by all seeds at one start (or at one size) does not show in the
spread between seeds and a plain t-test over seeds would be too sure of
itself. The variance of a contrast therefore adds, by the method of moments,
a seed part (one per group of independent seeds), an episode part and (for
contrasts over N) a shared per-N part estimated from the lack of fit of the
averaged curve.

**Reference distribution.** The studentised contrast is referred to the
*generalised* (fiducial) distribution of its variance components,
``T = sum_k sqrt(v_k / V) t_{d_k}`` with independent t variates of each
part's degrees of freedom: for two groups and no episode part it is the
Behrens-Fisher distribution, and its p-value is the generalised p-value of
Tsui and Weerahandi (1989). Unlike Satterthwaite's single df, which is
liberal in the tail when a small group (3 seeds) holds most of the variance
(4x the nominal rate at alpha = 0.005 in ``tests/analysis/test_calibration.py``),
it is conservative for every variance ratio, and with one dominant part it is
that part's t distribution. Satterthwaite's df is still reported (``df``) as
the effective degrees of freedom.

**Per-N means under skew** (:func:`crossed_bootstrap`): a few starts that
fail for every seed, or overdispersed counts, make the mean of a seeds x
episodes array skewed, and any t reference is liberal in one tail. The
two-way (pigeonhole) bootstrap-t resamples seeds and episodes independently,
studentises each resample by its own crossed standard error, and reads p-values
and intervals off the resampled t.

Exact sign tests (:func:`sign_test`) serve the claims whose unit is one
number per seed (learning onsets, per-seed trends over training); their
smallest attainable p-value is ``0.5 ** n`` (:func:`sign_test_floor`), which
the claims layer turns into "underpowered by design" when it cannot reach the
adjusted alpha. Rank-based and per-seed companions of every test live in
:mod:`swarmscale.analysis.robust`, power planning in
:mod:`swarmscale.analysis.power`.
"""

from __future__ import annotations

import functools
import logging
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import scipy.optimize
import scipy.special
import scipy.stats

logger = logging.getLogger(__name__)

__all__ = [
    "TestResult",
    "CrossedResult",
    "check_scores",
    "seed_episode_matrix",
    "crossed_contrast",
    "crossed_mean",
    "crossed_bootstrap",
    "crossed_bootstrap_per_size",
    "generalized_sf",
    "generalized_ppf",
    "VarianceTerm",
    "linear_design",
    "slope_contrast",
    "sign_test",
    "sign_test_floor",
    "sign_test_seeds_needed",
    "median_ci_exact",
    "holm",
    "a12",
    "iqm",
    "iqm_bootstrap_ci",
    "mean_bootstrap_ci",
    "learning_onset",
    "learning_onsets",
    "detrended_sd",
    "ALTERNATIVES",
]

ALTERNATIVES = ("two-sided", "less", "greater")


@dataclass(frozen=True)
class TestResult:
    """Outcome of one hypothesis test.

    Attributes:
        statistic: The test statistic (t, number of positive signs, ...).
        p_value: The p-value under the stated alternative.
        alternative: ``"two-sided"``, ``"less"`` or ``"greater"``.
        n: Number of independent units the test used (seeds, episodes).

    """

    __test__ = False  # not a pytest class

    statistic: float
    p_value: float
    alternative: str
    n: int


@dataclass(frozen=True)
class VarianceTerm:
    """One part of a contrast's variance.

    Attributes:
        part: ``seeds``, ``episodes`` or ``shared_n``.
        variance: Its contribution to the variance of the estimate.
        df: Its degrees of freedom (``S - 1``, ``E - 1`` or the lack-of-fit df).
        n: For a seed part, the number of seeds of its group (planning); else 0.
    """

    part: str
    variance: float
    df: float
    n: int = 0


_GEN_DRAWS = 8192
_INV_CHI2: dict[tuple[float, ...], np.ndarray] = {}


def _inv_chi2(dfs: tuple[float, ...]) -> np.ndarray:
    """``d / chi2_d`` for each df of ``dfs`` at ``_GEN_DRAWS`` stratified quantiles: (K, M).

    Latin-hypercube integration: each part's quantiles are exact strata, and a
    fixed permutation per (slot, df) makes the parts independent of each other.
    Nothing random at run time, so every p-value is bit-identical on rerun.
    """
    if dfs not in _INV_CHI2:
        u = (np.arange(_GEN_DRAWS) + 0.5) / _GEN_DRAWS
        rows = []
        for slot, df in enumerate(dfs):
            q = scipy.stats.chi2.ppf(u, df)
            perm = np.random.default_rng([20251101, slot, int(round(df * 1000))]).permutation(
                _GEN_DRAWS)
            rows.append(df / q[perm])
        _INV_CHI2[dfs] = np.vstack(rows)
    return _INV_CHI2[dfs]


@functools.lru_cache(maxsize=512)
def _gen_scale(terms: tuple[VarianceTerm, ...]) -> np.ndarray | float | None:
    """Conditional SD of the generalised T per chi-square draw (a float with one t part).

    Returns None when the variance is not positive; for a single finite-df part
    the caller uses Student's t instead (returned as the df, negated, to say so).
    """
    parts = [tm for tm in terms if tm.variance > 0]
    total = sum(tm.variance for tm in parts)
    if not parts or not total > 0:
        return None
    finite = [tm for tm in parts if np.isfinite(tm.df)]
    normal_share = sum(tm.variance for tm in parts if not np.isfinite(tm.df)) / total
    if not finite:
        return 1.0
    w = np.array([tm.variance / total for tm in finite])
    return np.sqrt(normal_share + w @ _inv_chi2(tuple(float(tm.df) for tm in finite)))


def _single_t_df(terms: Sequence[VarianceTerm]) -> float | None:
    parts = [tm for tm in terms if tm.variance > 0]
    return float(parts[0].df) if len(parts) == 1 else None


def generalized_sf(t: float, terms: Sequence[VarianceTerm]) -> float:
    """terms: the variance parts of a contrast; ``P(T >= t)`` for ``T = sum_k c_k t_{d_k}``.

    ``c_k = sqrt(v_k / V)``: the generalised (fiducial) reference distribution of
    a studentised contrast whose variance ``V = sum_k v_k`` adds independent
    mean squares with ``d_k`` degrees of freedom (Behrens-Fisher for two parts).
    Conditionally on the mean squares ``T`` is normal with variance
    ``sum_k c_k^2 d_k / chi2_{d_k}``, so ``P(T >= t)`` is the average of
    ``Phi(-t / sqrt(.))`` over the chi-square draws (:func:`_inv_chi2`). With one
    part it is Student's t with that part's df, exactly.
    """
    one = _single_t_df(terms)
    if one is not None:
        return float(scipy.stats.t.sf(t, one) if np.isfinite(one) else scipy.stats.norm.sf(t))
    scale = _gen_scale(tuple(terms))
    if scale is None:
        raise ValueError("terms: need a positive variance")
    return float(np.mean(scipy.special.ndtr(-t / scale)))


def generalized_ppf(prob: float, terms: Sequence[VarianceTerm], start: float = 0.0) -> float:
    """The ``prob`` quantile of :func:`generalized_sf`'s distribution (Newton's method)."""
    one = _single_t_df(terms)
    if one is not None:
        return float(scipy.stats.t.ppf(prob, one) if np.isfinite(one)
                     else scipy.stats.norm.ppf(prob))
    scale = _gen_scale(tuple(terms))
    if scale is None:
        raise ValueError("terms: need a positive variance")
    q = float(start)
    for _ in range(50):
        z = q / scale
        cdf = float(np.mean(scipy.special.ndtr(z)))
        pdf = float(np.mean(np.exp(-0.5 * z * z) / (math.sqrt(2 * math.pi) * scale)))
        step = (cdf - prob) / pdf
        q -= step
        if abs(step) < 1e-10 * max(1.0, abs(q)):
            break
    return q


def _nct_power(effect: float, se: np.ndarray, df: np.ndarray, alpha: float) -> np.ndarray:
    """P(reject) of a one-sided t-test at ``alpha`` for a true ``effect`` >= 0 (vectorised)."""
    finite = np.isfinite(df)
    d = np.where(finite, df, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ncp = np.where(se > 0, effect / np.where(se > 0, se, 1.0), np.inf)
        t_pow = scipy.stats.nct.sf(scipy.stats.t.ppf(1 - alpha, d), d, np.minimum(ncp, 1e6))
    z_pow = scipy.stats.norm.cdf(np.minimum(ncp, 1e6) - scipy.stats.norm.ppf(1 - alpha))
    out = np.where(finite, t_pow, z_pow)
    return np.where(se > 0, out, 1.0 if effect > 0 else 0.0)


@dataclass(frozen=True)
class CrossedResult:
    """A contrast over a seeds x episodes (x sizes) design, with its crossed variance.

    Attributes:
        estimate: The contrast averaged over seeds and episodes (for two
            groups: group a minus group b).
        se: Its standard error (square root of the method-of-moments variance).
        df: Satterthwaite's effective degrees of freedom of ``se`` (reported;
            p-values use the generalised distribution of ``terms``).
        n_seeds: Seeds per group, e.g. ``(8,)`` or ``(3, 8)``.
        n_episodes: Episodes shared by every seed (and group).
        components: Variance of the estimate by source: ``seeds``,
            ``episodes`` and ``shared_n`` (the shared per-N part; 0 when
            not estimated or estimated negative).
        terms: The variance parts with their degrees of freedom.
        null_t: Sorted bootstrap-t draws ``(estimate* - estimate) / se*``
            (:func:`crossed_bootstrap`); when given, p-values and intervals
            come from them instead of the generalised t.

    """

    estimate: float
    se: float
    df: float
    n_seeds: tuple[int, ...]
    n_episodes: int
    components: dict[str, float] = field(default_factory=dict)
    terms: tuple[VarianceTerm, ...] = ()
    null_t: np.ndarray | None = field(default=None, compare=False, repr=False)

    @property
    def method(self) -> str:
        """How p-values are computed: ``bootstrap-t``, ``generalized t`` or ``t``."""
        if self.null_t is not None:
            return "bootstrap-t"
        return "generalized t" if len([t for t in self.terms if t.variance > 0]) > 1 else "t"

    @property
    def t(self) -> float:
        """The t statistic ``estimate / se`` (+-inf or 0 when se is 0)."""
        return self._t(0.0)

    def _t(self, mu: float) -> float:
        d = self.estimate - mu
        if self.se > 0:
            return d / self.se
        return 0.0 if d == 0 else math.copysign(math.inf, d)

    def _sf(self, t: float) -> float:
        """P(T >= t) under the null of this result's reference distribution."""
        if self.null_t is not None:
            b = self.null_t.size
            return float((1 + b - np.searchsorted(self.null_t, t, side="left")) / (b + 1))
        if self.terms:
            return generalized_sf(t, self.terms)
        return float(scipy.stats.t.sf(t, self.df))

    def _cdf(self, t: float) -> float:
        """P(T <= t) under the null."""
        if self.null_t is not None:
            b = self.null_t.size
            return float((1 + np.searchsorted(self.null_t, t, side="right")) / (b + 1))
        return self._sf(-t)  # the generalised and t references are symmetric

    @property
    def min_p(self) -> float:
        """The smallest one-sided p-value the reference can give (``1 / (B + 1)`` for B draws)."""
        return 0.0 if self.null_t is None else 1.0 / (self.null_t.size + 1)

    def p_value(self, alternative: str = "two-sided", mu: float = 0.0) -> float:
        """P-value of ``estimate = mu`` against ``alternative``.

        Args:
            alternative: ``"two-sided"``, ``"less"`` or ``"greater"``.
            mu: The value under the null hypothesis (an equivalence margin, say).
        """
        _check_alternative(alternative)
        t = self._t(mu)
        if not np.isfinite(t):  # zero variance: the sign decides exactly
            hit = {"greater": t > 0, "less": t < 0, "two-sided": True}[alternative]
            return 0.0 if hit else 1.0
        if self.se == 0:
            return 1.0
        if alternative == "greater":
            return self._sf(t)
        if alternative == "less":
            return self._cdf(t)
        return float(min(1.0, 2 * min(self._sf(t), self._cdf(t))))

    def equivalence_p(self, margin: float) -> float:
        """TOST p-value that the true contrast lies inside ``(-margin, margin)``.

        Two one-sided tests: ``> -margin`` and ``< margin``; the larger p.
        """
        if not margin > 0:
            raise ValueError(f"margin: must be > 0, got {margin}")
        return max(self.p_value("greater", -margin), self.p_value("less", margin))

    def _quantile(self, prob: float) -> float:
        """The ``prob`` quantile of the null distribution of the studentised contrast."""
        if self.null_t is not None:
            return float(np.quantile(self.null_t, prob, method="inverted_cdf"))
        if not self.terms:
            return float(scipy.stats.t.ppf(prob, self.df) if np.isfinite(self.df)
                         else scipy.stats.norm.ppf(prob))
        start = float(scipy.stats.t.ppf(prob, self.df) if np.isfinite(self.df)
                      else scipy.stats.norm.ppf(prob))
        return generalized_ppf(prob, self.terms, start)

    def ci(self, level: float = 0.95) -> tuple[float, float]:
        """Two-sided interval at ``level``, the inversion of :meth:`p_value`."""
        if not 0.0 < level < 1.0:
            raise ValueError(f"level: must be in (0, 1), got {level}")
        if self.se == 0:
            return self.estimate, self.estimate
        lo_q, hi_q = self._quantile((1 - level) / 2), self._quantile((1 + level) / 2)
        return self.estimate - hi_q * self.se, self.estimate - lo_q * self.se

    def _planning(self, n_seeds: np.ndarray,
                  episode_factor: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """(se, Satterthwaite df) with every group at each of ``n_seeds`` seeds (vectorised).

        ``episode_factor``: the evaluation episodes multiplied by this (the episode
        part of the variance divided by it); the shared per-N part stays.
        """
        s = np.asarray(n_seeds, float)
        if not self.terms:
            return np.full(s.shape, self.se), np.full(s.shape, self.df)
        var = np.zeros(s.shape)
        den = np.zeros(s.shape)
        f = float(episode_factor)
        for tm in self.terms:
            scaled = tm.part == "seeds" and tm.n > 0
            if scaled:
                v, d = tm.variance * tm.n / s, s - 1
            elif tm.part == "episodes":
                v = np.full(s.shape, tm.variance / f)
                d = np.full(s.shape, (tm.df + 1) * f - 1)
            else:
                v, d = np.full(s.shape, tm.variance), np.full(s.shape, tm.df)
            var = var + v
            ok = (v > 0) & np.isfinite(d) & (d > 0)
            den = den + np.where(ok, v * v / np.where(ok, d, 1.0), 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            df = np.where(den > 0, var * var / np.where(den > 0, den, 1.0), np.inf)
        return np.sqrt(np.maximum(var, 0.0)), df

    def se_at(self, n_seeds: int) -> float:
        """The standard error with every group at ``n_seeds`` seeds (a planning figure).

        Each group's seed part scales by ``S_k / n_seeds``; the episode and
        shared-N parts stay (the same episodes and sizes).
        """
        return float(self._planning(np.array([n_seeds]))[0][0])

    def power_at(self, effect: float, alpha: float, n_seeds: int | np.ndarray,
                 two_sided: bool = False, episode_factor: float = 1.0) -> float | np.ndarray:
        """Approximate power to detect ``effect`` at ``alpha`` with ``n_seeds`` per group.

        The noncentral t: ``P(T_{df(S), |effect| / se(S)} > t_{1 - alpha, df(S)})`` with
        the seed parts scaled to ``S`` seeds (:meth:`se_at`) and Satterthwaite's df
        at ``S``: a planning figure from the study's own variance components, not a test.
        """
        scalar = np.ndim(n_seeds) == 0
        se, df = self._planning(np.atleast_1d(n_seeds), episode_factor)
        a = alpha / 2 if two_sided else alpha
        out = _nct_power(abs(effect), se, df, a)
        return float(out[0]) if scalar else out

    def equivalence_power_at(self, margin: float, alpha: float, n_seeds: int | np.ndarray,
                             episode_factor: float = 1.0) -> float | np.ndarray:
        """Approximate TOST power at ``alpha`` when the true contrast is 0 (``n_seeds`` per group).

        ``2 P(one one-sided test rejects) - 1``, each side a noncentral t at ``margin / se(S)``.
        """
        scalar = np.ndim(n_seeds) == 0
        se, df = self._planning(np.atleast_1d(n_seeds), episode_factor)
        out = np.maximum(0.0, 2 * _nct_power(margin, se, df, alpha) - 1)
        return float(out[0]) if scalar else out

    def seeds_needed(self, alpha: float, power: float = 0.8, effect: float | None = None,
                     two_sided: bool = False, equivalence_margin: float | None = None,
                     max_seeds: int = 1000, episode_factor: float = 1.0) -> int | None:
        """Seeds per group that would give ``power`` at ``alpha`` (a planning figure).

        Args:
            alpha: Level of the test (the family's strictest Holm step, say).
            power: Wanted power.
            effect: The effect to detect (the claim's stated smallest effect);
                default this result's own estimate (which only restates its p-value).
            two_sided: Whether the test is two-sided.
            equivalence_margin: When given, the seeds a TOST inside this margin
                needs when the true contrast is 0 (``effect`` is then ignored).
            max_seeds: Search limit.
            episode_factor: Plan for this many times the evaluation episodes.

        Returns:
            The fewest seeds (>= 2) reaching ``power``, or ``None`` when no number
            up to ``max_seeds`` does (the episode and shared-N parts alone are too
            large) or the effect is 0.
        """
        if not np.isfinite(self.se):
            return None
        grid = np.arange(2, max_seeds + 1)
        if equivalence_margin is not None:
            got = self.equivalence_power_at(equivalence_margin, alpha, grid, episode_factor)
        else:
            eff = self.estimate if effect is None else float(effect)
            if eff == 0:
                return None
            got = self.power_at(eff, alpha, grid, two_sided, episode_factor)
        hit = np.flatnonzero(np.asarray(got) >= power)
        return int(grid[hit[0]]) if hit.size else None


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


# --------------------------------------------------------------------------- crossed designs


def linear_design(sizes: np.ndarray, knot: float | None = None,
                  quadratic: bool = False) -> np.ndarray:
    """sizes: array (n_sizes,); design matrix (n_sizes, p) ``[1, n (, n^2) (, max(0, n - knot))]``.

    Columns are centred and scaled (``(n - mean) / sd``) before squaring, so the
    quadratic term is well conditioned; contrasts returned by
    :func:`slope_contrast` are in the units of ``n`` itself.
    """
    n = _check_1d(sizes, "sizes", 2)
    z = (n - n.mean()) / (n.std() or 1.0)
    cols = [np.ones_like(n), z]
    if quadratic:
        cols.append(z * z)
    if knot is not None:
        cols.append(np.maximum(0.0, n - float(knot)))
    return np.column_stack(cols)


def slope_contrast(design: np.ndarray, column: int) -> np.ndarray:
    """design: array (n_sizes, p); the row of the least-squares map for coefficient ``column``.

    ``contrast @ y`` is the OLS coefficient of that column for a curve
    ``y`` (n_sizes,). For :func:`linear_design`'s column 1 it is rescaled to
    the slope per unit of ``n``.
    """
    x = np.asarray(design, float)
    if x.ndim != 2 or x.shape[0] <= x.shape[1]:
        raise ValueError(f"design: need more sizes than parameters, got shape {x.shape}")
    if np.linalg.matrix_rank(x) < x.shape[1]:
        raise ValueError("design: columns are collinear at these sizes")
    return np.linalg.pinv(x)[column]


def _groups(groups: Sequence[np.ndarray]) -> list[np.ndarray]:
    out = []
    for k, y in enumerate(groups):
        a = np.asarray(y, dtype=float)
        if a.ndim == 2:
            a = a[:, None, :]
        if a.ndim != 3:
            raise ValueError(f"groups[{k}]: expected (n_seeds, n_episodes) or "
                             f"(n_seeds, n_sizes, n_episodes), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"groups[{k}]: contains NaN or inf (complete seeds x sizes x "
                             "episodes arrays only)")
        out.append(a)
    if not out:
        raise ValueError("groups: need at least one array")
    if len({a.shape[1:] for a in out}) != 1:
        raise ValueError(f"groups: sizes x episodes differ {[a.shape for a in out]}")
    return out


def crossed_contrast(
    groups: Sequence[np.ndarray],
    contrast: np.ndarray | None = None,
    design: np.ndarray | None = None,
    signs: Sequence[float] | None = None,
) -> CrossedResult:
    """groups: arrays (n_seeds_k, n_sizes, n_episodes); a contrast over N with crossed variance.

    The estimate is ``sum_k signs[k] * mean_{s,e}(contrast @ y_k[s, :, e])``:
    one group (a policy, or a per-episode difference of two policies run by
    the same seeds) or two groups with independent seeds (``signs = (1, -1)``)
    evaluated on the same episodes. Its variance, by the method of moments
    under the crossed random-effects model
    ``y_k[s, n, e] = mu_k(n) + seed_k[s](n) + episode_k[e](n) + shared_k[n] + noise``:

    * seeds: ``MS_seed / (S_k E)`` per group (the variance of the seed means;
      its seed x episode share is also in the episode part, a small,
      conservative double count that keeps every coefficient positive);
    * episodes: the sample variance over episodes of the signed seed-mean
      contrast, divided by E (effects of a start shared by every seed);
    * shared per N (only with ``design``, for contrasts over N): the lack of
      fit (mean square in the residual space of ``design``) of the averaged
      curve, times ``||contrast||^2``. It catches effects shared by every
      seed and episode at one size, which no spread between seeds or
      episodes can show.

    p-values and intervals refer the studentised estimate to the generalised
    distribution of these parts (:func:`generalized_sf`); Satterthwaite's
    formula gives the reported effective degrees of freedom.

    Args:
        groups: One array per group. 2-D arrays (n_seeds, n_episodes) are
            one size (``contrast`` defaults to ``[1]``).
        contrast: Weights over sizes (n_sizes,); default the mean over sizes.
        design: Design matrix (n_sizes, p) whose residual space estimates the
            shared per-N part; ``None`` leaves that part out.
        signs: Weight of each group (default ``+1`` for one group, ``(+1,
            -1)`` for two).

    Returns:
        The estimate with its standard error and df.

    Raises:
        ValueError: On bad shapes, NaN, or a design with no residual degrees
            of freedom.

    Shapes:
        groups[k]: (S_k, J, E); contrast: (J,); design: (J, p).

    """
    ys = _groups(groups)
    _, n_sizes, n_ep = ys[0].shape
    w = np.ones(len(ys)) if signs is None else np.asarray(signs, float)
    if signs is None and len(ys) == 2:
        w = np.array([1.0, -1.0])
    if w.shape != (len(ys),):
        raise ValueError(f"signs: expected {len(ys)} values, got {w.shape}")
    c = (np.full(n_sizes, 1.0 / n_sizes) if contrast is None
         else _check_1d(contrast, "contrast", n_sizes))
    if c.size != n_sizes:
        raise ValueError(f"contrast: expected {n_sizes} weights, got {c.size}")
    terms: list[tuple[float, float, float, str, int]] = []  # (coef, mean square, df, part, n)
    b = [np.einsum("sje,j->se", y, c) for y in ys]  # (S_k, E)
    estimate = float(sum(wk * bk.mean() for wk, bk in zip(w, b, strict=True)))
    for wk, bk in zip(w, b, strict=True):
        s = bk.shape[0]
        if s < 2:
            continue
        rs = bk.mean(axis=1)
        ms_s = n_ep * float(np.sum((rs - rs.mean()) ** 2)) / (s - 1)
        if n_ep < 2:
            terms.append((wk * wk / s, ms_s, s - 1, "seeds", s))
            continue
        # MS_seed / (S E) also holds the seed x episode part that the episode term
        # counts again; subtracting it (the unbiased form) put a negative term into
        # Satterthwaite's df and ran 8% false positives at 3 seeds. Counting it twice
        # costs ~1% of the variance when E = 32 and seeds differ at all.
        terms.append((wk * wk / (s * n_ep), ms_s, s - 1, "seeds", s))
    if n_ep >= 2:
        delta = sum(wk * bk.mean(axis=0) for wk, bk in zip(w, b, strict=True))
        terms.append((1.0 / n_ep, float(np.var(delta, ddof=1)), n_ep - 1, "episodes", 0))
    if design is not None:
        terms += [(*t, 0) for t in _shared_n_terms(ys, w, np.asarray(design, float),
                                                   float(c @ c))]
    var = sum(k * ms for k, ms, _, _, _ in terms)
    if not var > 0:
        var, df = 0.0, math.inf
    else:
        den = sum((k * ms) ** 2 / d for k, ms, d, _, _ in terms if d > 0 and ms > 0)
        df = var * var / den if den > 0 else math.inf
    parts = {p: float(sum(k * ms for k, ms, _, q, _ in terms if q == p))
             for p in ("seeds", "episodes", "shared_n")}
    vterms = tuple(VarianceTerm(q, float(k * ms), float(d), int(n))
                   for k, ms, d, q, n in terms)
    return CrossedResult(estimate, math.sqrt(max(var, 0.0)), float(df),
                         tuple(int(y.shape[0]) for y in ys), int(n_ep), parts, vterms)


def _shared_n_terms(ys: list[np.ndarray], w: np.ndarray, design: np.ndarray,
                    c2: float) -> list[tuple[float, float, float, str]]:
    """The shared per-N term of :func:`crossed_contrast`: lack of fit of the averaged curve.

    The mean square of the signed seed- and episode-averaged curve around
    ``design`` (its residual space) estimates the variance of a component
    shared at each N plus the seed x N and episode x N noise that survives
    the averaging. The method-of-moments form would subtract that noise; it
    put negative terms into Satterthwaite's df and ran 6.5% false positives on
    a convex null, while the plain mean square (a conservative double count of
    a small noise share) stayed at 4% with the same power on planted kinks.
    """
    n_sizes = ys[0].shape[1]
    if design.shape[0] != n_sizes:
        raise ValueError(f"design: expected {n_sizes} rows, got {design.shape[0]}")
    q = n_sizes - np.linalg.matrix_rank(design)
    if q < 1:
        raise ValueError(f"design: no residual degrees of freedom with {n_sizes} sizes")
    proj = np.eye(n_sizes) - design @ np.linalg.pinv(design)
    d = sum(wk * (proj @ y.mean(axis=(0, 2))) for wk, y in zip(w, ys, strict=True))  # (J,)
    return [(c2, float(np.sum(d ** 2)) / q, q, "shared_n")]


def crossed_mean(y: np.ndarray) -> CrossedResult:
    """y: array (n_seeds, n_episodes); its mean with the crossed seeds x episodes variance.

    Shorthand for :func:`crossed_contrast` of one group at one size.
    """
    return crossed_contrast([np.asarray(y, float)])


def _crossed_se_batch(y: np.ndarray) -> np.ndarray:
    """y: array (B, S, E); the crossed standard error of each resample's mean (one group).

    The same arithmetic as :func:`crossed_contrast` for one group at one size:
    ``var(seed means) / S + var(episode means) / E``.
    """
    _, s, e = y.shape
    var = np.zeros(y.shape[0])
    if s >= 2:
        var = var + y.mean(axis=2).var(axis=1, ddof=1) / s
    if e >= 2:
        var = var + y.mean(axis=1).var(axis=1, ddof=1) / e
    return np.sqrt(var)


SE_FLOOR = 0.5
"""Each bootstrap resample's standard error is at least this share of the sample's."""


def crossed_bootstrap(y: np.ndarray, rng: np.random.Generator, n_boot: int = 2000,
                      contrast: np.ndarray | None = None) -> CrossedResult:
    """y: array (n_seeds, n_episodes) or (n_seeds, n_sizes, n_episodes); two-way bootstrap-t.

    The mean (or ``contrast`` over sizes) of one group, with p-values and
    intervals from the pigeonhole bootstrap-t: each resample draws seeds and
    episodes independently with replacement (rows and columns of the crossed
    array, so the pairing of every seed with every start is kept), and is
    studentised by its own crossed standard error (floored at ``SE_FLOOR`` times
    the sample's, so that a resample of sparse counts that misses every non-zero
    cell gives a finite t). A skewed mean (a few starts that fail for every seed,
    overdispersed counts) then gets a skewed null distribution instead of a
    symmetric t. The point estimate, standard error, df and parts are
    :func:`crossed_contrast`'s.

    Args:
        y: One group's values; for a paired comparison, the per-episode difference.
        rng: Source of the resampling.
        n_boot: Resamples; the smallest one-sided p is ``1 / (n_boot + 1)``.
        contrast: Weights over sizes (n_sizes,) for a 3-D ``y``; default the mean.

    Returns:
        A :class:`CrossedResult` with ``null_t`` set.

    Raises:
        ValueError: On bad shapes or NaN (as :func:`crossed_contrast`).

    Shapes:
        y: (S, E) or (S, J, E); contrast: (J,).
    """
    if int(n_boot) < 1:
        raise ValueError(f"n_boot: must be >= 1, got {n_boot}")
    (a,) = _groups([y])
    base = crossed_contrast([a], contrast)
    c = (np.full(a.shape[1], 1.0 / a.shape[1]) if contrast is None
         else np.asarray(contrast, float))
    b = np.einsum("sje,j->se", a, c)  # (S, E)
    s, e = b.shape
    if base.se == 0:
        return base
    si = rng.integers(0, s, size=(int(n_boot), s))
    ei = rng.integers(0, e, size=(int(n_boot), e))
    rs = b[si[:, :, None], ei[:, None, :]]  # (B, S, E)
    num = rs.mean(axis=(1, 2)) - base.estimate
    # A resample that misses every non-zero cell of sparse counts has se* = 0 and an
    # infinite t*; flooring se* at half the sample's own se keeps such resamples finite
    # (they made the test powerless on near-zero counts) and leaves the others as they are.
    se = np.maximum(_crossed_se_batch(rs), SE_FLOOR * base.se)
    tb = num / se
    return CrossedResult(base.estimate, base.se, base.df, base.n_seeds, base.n_episodes,
                         base.components, base.terms, np.sort(tb))


def crossed_bootstrap_per_size(y: np.ndarray, rng: np.random.Generator,
                               n_boot: int = 2000) -> list[CrossedResult]:
    """y: array (n_seeds, n_sizes, n_episodes); :func:`crossed_bootstrap` of each size's mean.

    The same resampled seeds and episodes serve every size (each size's p-value is
    a valid bootstrap-t p on its own; sharing the draws only correlates them, as
    the sizes are), so one call does the work of ``n_sizes``.

    Shapes:
        y: (S, J, E) -> a list of J results.
    """
    if int(n_boot) < 1:
        raise ValueError(f"n_boot: must be >= 1, got {n_boot}")
    (a,) = _groups([y])
    s, j, e = a.shape
    si = rng.integers(0, s, size=(int(n_boot), s))
    ei = rng.integers(0, e, size=(int(n_boot), e))
    out = []
    for k in range(j):
        b = a[:, k, :]
        base = crossed_contrast([b])
        if base.se == 0:
            out.append(base)
            continue
        rs = b[si[:, :, None], ei[:, None, :]]
        se = np.maximum(_crossed_se_batch(rs), SE_FLOOR * base.se)
        tb = (rs.mean(axis=(1, 2)) - base.estimate) / se
        out.append(CrossedResult(base.estimate, base.se, base.df, base.n_seeds,
                                 base.n_episodes, base.components, base.terms, np.sort(tb)))
    return out


# --------------------------------------------------------------------------- exact tests


def sign_test(x: np.ndarray, alternative: str = "greater", mu: float = 0.0) -> TestResult:
    """x: array (n,), one value per independent unit; exact sign test of median(x) = mu.

    ``alternative="greater"`` tests that the median exceeds ``mu``. Values
    equal to ``mu`` are dropped (the usual convention); +-inf is allowed (a
    censored value lies on its side of any finite ``mu``). The statistic is
    the number of values above ``mu``.

    Args:
        x: The sample; NaN values are dropped.
        alternative: ``"two-sided"``, ``"less"`` or ``"greater"``.
        mu: The median under the null hypothesis.

    Returns:
        Count above ``mu`` and the exact binomial p-value; ``n`` counts the
        non-tied values.

    """
    _check_alternative(alternative)
    v = _check_1d(x, "x", 0)
    v = v[~np.isnan(v)]
    d = v - mu
    d = d[d != 0]
    n = int(d.size)
    if n == 0:
        return TestResult(0.0, 1.0, alternative, 0)
    k = int(np.sum(d > 0))
    res = scipy.stats.binomtest(k, n, 0.5, alternative=alternative)
    return TestResult(float(k), float(res.pvalue), alternative, n)


def sign_test_floor(n: int, two_sided: bool = False) -> float:
    """n: number of units; the smallest p-value an exact sign test on n units can return."""
    if n < 1:
        return 1.0
    return min(1.0, (2.0 if two_sided else 1.0) * 0.5 ** int(n))


def sign_test_seeds_needed(alpha: float, two_sided: bool = False) -> int:
    """The fewest units whose sign-test floor (:func:`sign_test_floor`) is at most ``alpha``."""
    if not 0 < alpha < 1:
        raise ValueError(f"alpha: must be in (0, 1), got {alpha}")
    return max(1, math.ceil(math.log2((2.0 if two_sided else 1.0) / alpha) - 1e-12))


def median_ci_exact(x: np.ndarray, level: float = 0.95) -> tuple[float, float, float, float]:
    """x: array (n,); the median with the distribution-free order-statistic interval.

    The interval ``[x_(j), x_(n + 1 - j)]`` with the largest j whose coverage
    ``1 - 2 P(Binom(n, 1/2) < j)`` is at least ``level``; it is the
    inversion of the sign test. With too few values for ``level`` it is the
    range ``[min, max]`` and its (lower) coverage is returned, so a reader
    sees how much the interval is worth. +-inf values are allowed.

    Returns:
        ``(median, ci_low, ci_high, coverage)``; NaN for an empty sample.

    """
    v = _check_1d(x, "x", 0)
    v = np.sort(v[~np.isnan(v)])
    n = v.size
    if n == 0:
        return float("nan"), float("nan"), float("nan"), float("nan")
    med = float(np.median(v))
    best_j, cover = 1, 1 - 2 * 0.5 ** n
    for j in range(1, n // 2 + 1):
        cov = 1 - 2 * float(scipy.stats.binom.cdf(j - 1, n, 0.5))
        if cov >= level:
            best_j, cover = j, cov
        else:
            break
    return med, float(v[best_j - 1]), float(v[n - best_j]), float(cover)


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




# --------------------------------------------------------------------------- learning onset


def _centred_mean(v: np.ndarray, points: int) -> np.ndarray:
    """v: array (n,); centred moving average over ``points`` values (shrinking at the ends)."""
    h = max(0, (int(points) - 1) // 2)
    csum = np.concatenate([[0.0], np.cumsum(v)])
    idx = np.arange(v.size)
    lo = np.maximum(0, idx - h)
    hi = np.minimum(v.size, idx + h + 1)
    return (csum[hi] - csum[lo]) / (hi - lo)


def learning_onset(episodes: np.ndarray, values: np.ndarray, window: float = 50,
                   threshold: float = 0.5, smooth: int = 3, initial_fraction: float = 0.1,
                   final_fraction: float = 0.25) -> float:
    """episodes, values: arrays (n_points,), one seed's validation curve; its onset episode.

    Definition (first crossing that holds): the curve is smoothed by a centred
    moving average over ``smooth`` points (no lag: a trailing mean would put
    every onset half a window late). The initial level is the median of the
    first ``initial_fraction`` of the points, the final level the median of the
    last ``final_fraction`` (a median, so late dips do not move it). The
    level to cross is ``initial + threshold * (final - initial)``. The onset is
    the first point's episode t at which the smoothed curve is at or above the
    level at every point in ``[t, t + window]`` episodes. Later dips below
    the level do not move it; that is what makes it a first-crossing
    estimator rather than a last-dip one.

    Args:
        episodes: Episode of each point, increasing (validation rounds).
        values: The curve (e.g. greedy validation return); NaN points are dropped.
        window: Episodes the smoothed curve must stay at or above the level.
        threshold: Fraction of the way from the initial to the final level.
        smooth: Points in the centred moving average (1 = none).
        initial_fraction: Share of the points that defines the initial level.
        final_fraction: Share of the points that defines the final level.

    Returns:
        The onset episode; ``inf`` if the final level does not exceed the
        initial one (nothing learned) or the level is first held too late to
        see ``window`` episodes after it (a right-censored onset); NaN if
        fewer than 4 points are finite.

    """
    ep = _check_1d(episodes, "episodes", 1)
    v = _check_1d(values, "values", 1)
    if ep.shape != v.shape:
        raise ValueError(f"episodes and values: lengths differ ({ep.size} vs {v.size})")
    if not 0 < threshold < 1:
        raise ValueError(f"threshold: must be in (0, 1), got {threshold}")
    if window < 0:
        raise ValueError(f"window: must be >= 0 episodes, got {window}")
    ok = np.isfinite(v) & np.isfinite(ep)
    ep, v = ep[ok], v[ok]
    if v.size < 4:
        return float("nan")
    if np.any(np.diff(ep) <= 0):
        raise ValueError("episodes: must be strictly increasing")
    s = _centred_mean(v, smooth)
    k0 = max(1, math.ceil(initial_fraction * v.size))
    k1 = max(1, math.ceil(final_fraction * v.size))
    initial, final = float(np.median(v[:k0])), float(np.median(v[-k1:]))
    if not final > initial:
        return float("inf")
    level = initial + threshold * (final - initial)
    above = s >= level
    # bad[i]: number of points below the level among points 0..i-1
    bad = np.concatenate([[0], np.cumsum(~above)])
    end = np.searchsorted(ep, ep + window, side="right")  # points in [t, t + window]
    holds = (bad[end] - bad[np.arange(ep.size)] == 0) & (ep + window <= ep[-1])
    hit = np.flatnonzero(holds)
    return float(ep[hit[0]]) if hit.size else float("inf")


def learning_onsets(episodes: np.ndarray, curves: np.ndarray, **kwargs) -> np.ndarray:
    """episodes: array (n_points,), curves: array (n_seeds, n_points); onset per seed.

    Keyword arguments are those of :func:`learning_onset`.
    """
    arr = check_scores(curves, "curves", min_cols=1)
    return np.array([learning_onset(episodes, row, **kwargs) for row in arr])


def detrended_sd(x: np.ndarray, y: np.ndarray) -> float:
    """x, y: arrays (n,); SD of y around its least-squares line in x (ddof 2), NaN if n < 3.

    The variability of a curve inside a window without the part a trend
    through the window would add.
    """
    x = _check_1d(x, "x", 0)
    y = _check_1d(y, "y", 0)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3 or np.ptp(x) == 0:
        return float("nan")
    coef = np.polyfit(x, y, 1)
    res = y - np.polyval(coef, x)
    return float(np.sqrt(np.sum(res ** 2) / (x.size - 2)))
