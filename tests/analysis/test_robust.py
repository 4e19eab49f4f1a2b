"""Robust companions and the diverged-seed screen: hand-computed values."""

import math

import numpy as np
import pytest
import scipy.stats

from swarmscale.analysis import robust


def test_sign_companion_is_the_exact_sign_test_with_the_median_interval():
    v = np.array([0.3, 0.1, -0.2, 0.4, 0.5, 0.2, 0.6, 0.7])
    r = robust.sign_companion(v)
    assert r.p_greater == pytest.approx(scipy.stats.binomtest(7, 8, 0.5, "greater").pvalue)
    assert r.p_less == pytest.approx(scipy.stats.binomtest(7, 8, 0.5, "less").pvalue)
    assert r.estimate == pytest.approx(0.35)
    # 8 values: [x_(2), x_(7)] has coverage 1 - 2 P(Bin(8, .5) <= 1) = 0.9297 < 0.95, so the
    # interval is the range with coverage 1 - 2 / 256
    assert (r.ci_low, r.ci_high) == (-0.2, 0.7) and r.coverage == pytest.approx(1 - 2 / 256)
    assert r.min_p == pytest.approx(1 / 256) and r.n == 8
    assert r.p_value("two-sided") == pytest.approx(2 * min(r.p_greater, r.p_less))
    with pytest.raises(ValueError, match="alternative"):
        r.p_value("up")


def test_mann_whitney_null_matches_enumeration():
    import itertools
    m, n = 3, 4
    counts = np.zeros(m * n + 1)
    for pos in itertools.combinations(range(m + n), m):
        ranks = np.array(pos)  # positions of group a among the sorted values
        u = int(np.sum(ranks - np.arange(m)))  # a values above this many b values
        counts[u] += 1
    np.testing.assert_allclose(robust.mann_whitney_null(m, n), counts / counts.sum())
    with pytest.raises(ValueError, match="at least one"):
        robust.mann_whitney_null(0, 3)


def test_rank_companion_agrees_with_scipy_and_hodges_lehmann_by_hand():
    a = np.array([1.0, 2.0, 3.5])
    b = np.array([0.0, 0.5, 1.2, 1.4, 0.1])
    r = robust.rank_companion(a, b)
    ref = scipy.stats.mannwhitneyu(a, b, alternative="greater", method="exact").pvalue
    assert r.p_greater == pytest.approx(ref)
    diffs = np.sort((a[:, None] - b[None, :]).ravel())
    assert r.estimate == pytest.approx(np.median(diffs))
    assert r.ci_low <= r.estimate <= r.ci_high
    assert r.min_p == pytest.approx(1 / math.comb(8, 3))
    assert r.n == 3 and r.n_reference == 5


def test_hodges_lehmann_interval_coverage_is_exact():
    rng = np.random.default_rng(1)
    x, y = rng.normal(0, 1, 8), rng.normal(0.25, 1, 8)
    _, lo, hi, cover = robust.hodges_lehmann_ci(x, y, 0.95)
    d = np.sort((x[:, None] - y[None, :]).ravel())
    k = int(np.flatnonzero(d == lo)[0]) + 1  # lo is the k-th smallest difference
    assert hi == d[d.size - k]
    pmf = robust.mann_whitney_null(8, 8)
    assert cover == pytest.approx(1 - 2 * pmf[:k].sum()) and cover >= 0.95
    assert 1 - 2 * pmf[:k + 1].sum() < 0.95  # the narrowest interval with that coverage


def test_modified_z_and_the_diverged_rule():
    v = np.array([0.2, 0.21, 0.19, 0.22, 0.18, 0.2, 0.21, 1.1])
    z = robust.modified_z(v)
    med, mad = np.median(v), np.median(np.abs(v - np.median(v)))
    assert z[-1] == pytest.approx(0.6745 * (1.1 - med) / mad, rel=1e-3)
    flags = robust.diverged_seeds(v, threshold=3.5, min_gap=0.3)
    assert flags.tolist() == [False] * 7 + [True]
    assert not robust.diverged_seeds(v, threshold=3.5, min_gap=1.0).any()  # the gap rule
    assert not robust.diverged_seeds(v, 3.5, 0.3, direction="less").any()
    assert not robust.diverged_seeds(v[:2], 3.5).any()  # too few seeds for a centre
    # MAD = 0 (most seeds identical): the mean absolute deviation takes its place
    same = np.array([0.2, 0.2, 0.2, 0.2, 0.2, 0.9])
    assert robust.modified_z(same)[-1] == pytest.approx(0.7 / (1.253314 * 0.7 / 6))
    with pytest.raises(ValueError, match="direction"):
        robust.diverged_seeds(v, direction="up")


def test_difference_scale_ignores_drifts_and_steps():
    rng = np.random.default_rng(0)
    noise = rng.normal(0, 1.0, 400)
    base = robust.difference_scale(noise)
    assert base == pytest.approx(1.0, rel=0.1)  # second differences / sqrt(6)
    t = np.arange(400.0)
    assert robust.difference_scale(noise + 0.3 * t) == pytest.approx(base, rel=1e-9)  # drift
    step = noise + np.where(t >= 200, 30.0, 0.0)
    assert robust.difference_scale(step) == pytest.approx(base, rel=0.05)  # excluded
    assert np.isnan(robust.difference_scale(np.array([1.0, 2.0, np.nan, 3.0])))
