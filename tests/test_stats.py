import numpy as np
import pytest

from swarmscale import stats


def test_page_trend_hand_computed_l():
    # Within-row ranks: row0 [1,2,3], row1 [1,3,2], row2 [2,1,3]
    # column rank sums R = [4, 6, 8]; L = 1*4 + 2*6 + 3*8 = 40.
    scores = np.array([[0.1, 0.2, 0.3], [0.1, 0.5, 0.4], [0.3, 0.2, 0.9]])
    res = stats.page_trend(scores)
    assert res.statistic == pytest.approx(40.0)
    assert res.n == 3
    assert 0 < res.p_value < 1
    # Perfectly increasing 3x3: R = [3, 6, 9]; L = 3 + 12 + 27 = 42, the maximum.
    res_max = stats.page_trend(np.array([[1, 2, 3], [2, 3, 4], [0, 5, 9]]))
    assert res_max.statistic == pytest.approx(42.0)
    assert res_max.p_value < res.p_value
    # Reversing the direction: the reversed columns have R = [8, 6, 4]; L = 8 + 12 + 12 = 32.
    assert stats.page_trend(scores, increasing=False).statistic == pytest.approx(32.0)


def test_page_trend_drops_incomplete_rows_and_checks_shape():
    scores = np.array([[1, 2, 3], [1, 2, np.nan], [1, 2, 3]], dtype=float)
    assert stats.page_trend(scores).n == 2
    with pytest.raises(ValueError, match="2-D"):
        stats.page_trend(np.arange(5.0))
    with pytest.raises(ValueError, match="3 columns"):
        stats.page_trend(np.ones((4, 2)))


def test_a12_hand_computed():
    # pairs x>y: (3,2) -> 1; ties: (2,2), (3,3) -> 2; A = (1 + 0.5*2) / 9 = 2/9
    assert stats.a12([1, 2, 3], [2, 3, 4]) == pytest.approx(2 / 9)
    assert stats.a12([2, 3, 4], [1, 2, 3]) == pytest.approx(1 - 2 / 9)
    assert stats.a12([5, 6], [1, 2]) == 1.0
    assert stats.a12([1, 1], [1, 1]) == 0.5


def test_a12_bootstrap_deterministic():
    x, y = np.arange(10.0), np.arange(10.0) + 3
    r1 = stats.a12_bootstrap_ci(x, y, np.random.default_rng(7), n_boot=200)
    r2 = stats.a12_bootstrap_ci(x, y, np.random.default_rng(7), n_boot=200)
    assert r1 == r2
    est, lo, hi = r1
    assert lo <= est <= hi
    with pytest.raises(ValueError, match="equal lengths"):
        stats.a12_bootstrap_ci(x, y[:5], np.random.default_rng(0), paired=True)


def test_iqm_small_array():
    # 8 values, 25% trimmed: drop 2 lowest (0, 1) and 2 highest (6, 100): mean(2,3,4,5) = 3.5
    assert stats.iqm([0, 1, 2, 3, 4, 5, 6, 100]) == pytest.approx(3.5)
    assert stats.iqm([[0, 1, 2, 3], [4, 5, 6, 100]]) == pytest.approx(3.5)
    assert np.isnan(stats.iqm([np.nan]))


def test_iqm_bootstrap_bit_identical_and_seed_level():
    rng = np.random.default_rng(0)
    scores = rng.normal(size=(8, 20))
    a = stats.iqm_bootstrap_ci(scores, np.random.default_rng(123), n_boot=300)
    b = stats.iqm_bootstrap_ci(scores, np.random.default_rng(123), n_boot=300)
    c = stats.iqm_bootstrap_ci(scores, np.random.default_rng(124), n_boot=300)
    assert a == b  # bit-identical
    assert a != c
    assert a[1] < a[0] < a[2]
    # a single seed: resampling seeds cannot vary anything
    one = stats.iqm_bootstrap_ci(scores[:1], np.random.default_rng(0), n_boot=50)
    assert one[0] == one[1] == one[2]
    with pytest.raises(ValueError, match="2-D"):
        stats.iqm_bootstrap_ci(np.ones(5), np.random.default_rng(0))
    with pytest.raises(ValueError, match="n_boot"):
        stats.iqm_bootstrap_ci(scores, np.random.default_rng(0), n_boot=0)


def test_holm_known_values():
    # sorted p: 0.01*3 = 0.03, 0.03*2 = 0.06, 0.04*1 = 0.04 -> monotone max: 0.03, 0.06, 0.06
    adj, rej = stats.holm([0.01, 0.04, 0.03])
    np.testing.assert_allclose(adj, [0.03, 0.06, 0.06])
    assert rej.tolist() == [True, False, False]
    adj, rej = stats.holm([0.01, np.nan, 0.04])
    np.testing.assert_allclose(adj, [0.02, np.nan, 0.04])
    assert rej.tolist() == [True, False, True]


def test_spearman_cluster_bootstrap():
    sizes = np.array([15, 20, 25, 29])
    rng = np.random.default_rng(1)
    scores = sizes[None, :] * 0.1 + rng.normal(0, 0.05, size=(6, 4))
    rho, lo, hi = stats.spearman_cluster_bootstrap(scores, sizes, np.random.default_rng(5), 300)
    assert rho > 0.8 and lo > 0.5 and hi <= 1.0
    again = stats.spearman_cluster_bootstrap(scores, sizes, np.random.default_rng(5), 300)
    assert again == (rho, lo, hi)
    with pytest.raises(ValueError, match="one per column"):
        stats.spearman_cluster_bootstrap(scores, sizes[:3], np.random.default_rng(0))


def test_spearman_perfect():
    res = stats.spearman([1, 2, 3, 4], [2, 4, 8, 16], alternative="greater")
    assert res.statistic == pytest.approx(1.0)


def test_hinge_recovers_slope_change():
    rng = np.random.default_rng(42)
    sizes = np.arange(15, 31)
    seeds = np.arange(8)
    n = np.tile(sizes, seeds.size).astype(float)
    g = np.repeat(seeds, sizes.size)
    intercept = rng.normal(0, 0.2, size=seeds.size)[g]
    y = 0.1 + 0.02 * n + 0.05 * np.maximum(0, n - 20) + intercept + rng.normal(0, 0.01, n.size)
    res = stats.hinge_mixedlm(y, n, g, knot=20)
    assert res.hinge_slope == pytest.approx(0.05, abs=0.005)
    assert res.slope == pytest.approx(0.02, abs=0.005)
    assert res.p_greater < 1e-6
    assert res.p_less > 0.99
    lo, hi = res.ci()
    assert lo < 0.05 < hi
    # no acceleration: the hinge slope is near zero and not significant at 1e-3
    y0 = 0.02 * n + intercept + rng.normal(0, 0.01, n.size)
    flat = stats.hinge_mixedlm(y0, n, g, knot=20)
    assert abs(flat.hinge_slope) < 0.005
    with pytest.raises(ValueError, match="each side"):
        stats.hinge_mixedlm(y, np.full(n.size, 25.0), g, knot=20)
    with pytest.raises(ValueError, match="lengths differ"):
        stats.hinge_mixedlm(y, n[:-1], g, knot=20)


def test_wilcoxon_paired():
    x = np.arange(1.0, 11.0)
    y = x + 1.0 + np.linspace(0, 0.5, 10)
    assert stats.wilcoxon_paired(x, y, "less").p_value < 0.01
    assert stats.wilcoxon_paired(x, y, "greater").p_value > 0.99
    same = stats.wilcoxon_paired(x, x)
    assert same.p_value == 1.0
    with pytest.raises(ValueError, match="alternative"):
        stats.wilcoxon_paired(x, y, "bigger")


def test_one_sample_mean_test_constant_and_t():
    assert stats.one_sample_mean_test(np.zeros(10), 1.0, "less").p_value == 0.0
    assert stats.one_sample_mean_test(np.full(10, 2.0), 1.0, "less").p_value == 1.0
    v = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    # mean 0.25, sd 0.4629, t = (0.25 - 1) / (0.4629 / sqrt(8)) = -4.583
    res = stats.one_sample_mean_test(v, 1.0, "less")
    assert res.statistic == pytest.approx(-4.5826, abs=1e-3)
    assert res.p_value < 0.01


def test_learning_onset_step_curve():
    # 50 zeros then 50 ones, window 10: s[j] averages episodes j..j+9 and first reaches the
    # midpoint 0.5 at j = 45 (episodes 45..54 hold five ones), so the onset is episode 54.
    curve = np.r_[np.zeros(50), np.ones(50)]
    assert stats.learning_onset(curve, window=10) == 54.0
    # no learning -> NaN
    assert np.isnan(stats.learning_onset(np.r_[np.ones(50), np.zeros(50)], window=10))
    # a dip below the midpoint late in training moves the onset after the dip
    dip = curve.copy()
    dip[80:90] = 0.0
    assert stats.learning_onset(dip, window=10) > 85
    onsets = stats.learning_onsets(np.vstack([curve, curve]), window=10)
    assert onsets.tolist() == [54.0, 54.0]
    with pytest.raises(ValueError, match="window"):
        stats.learning_onset(curve, window=0)


def test_mean_and_median_bootstrap():
    rng = np.random.default_rng(3)
    mean, lo, hi = stats.mean_bootstrap_ci(np.arange(10.0), rng, 200)
    assert mean == 4.5 and lo < 4.5 < hi
    m, lo, hi = stats.mean_bootstrap_ci(np.ones((4, 5)), np.random.default_rng(0), 20)
    assert m.shape == (5,) and np.all(lo == 1) and np.all(hi == 1)
    med, lo, hi = stats.median_bootstrap_ci([1.0, 2.0, 3.0, np.nan], np.random.default_rng(0), 50)
    assert med == 2.0 and 1.0 <= lo <= hi <= 3.0


def test_cluster_bootstrap_vectorised_matches_loop():
    rng = np.random.default_rng(4)
    sizes = np.array([15.0, 20.0, 25.0, 29.0])
    scores = rng.normal(size=(5, 4)) + sizes * 0.05
    idx = np.random.default_rng(8).integers(0, 5, size=(50, 5))
    fast = stats._rowwise_spearman(np.broadcast_to(sizes, scores.shape)[idx].reshape(50, -1),
                                   scores[idx].reshape(50, -1))
    slow = np.array([stats._pooled_rho(sizes, scores[row]) for row in idx])
    np.testing.assert_allclose(fast, slow, atol=1e-12)


def test_iqm_bootstrap_nan_padded_equals_loop_definition():
    scores = np.arange(12.0).reshape(3, 4)
    ragged = scores.copy()
    ragged[0, 3] = np.nan
    a = stats.iqm_bootstrap_ci(scores, np.random.default_rng(2), n_boot=40)
    b = stats.iqm_bootstrap_ci(ragged, np.random.default_rng(2), n_boot=40)
    assert a[0] == pytest.approx(stats.iqm(scores)) and b[0] == pytest.approx(stats.iqm(ragged))
    idx = np.random.default_rng(2).integers(0, 3, size=(40, 3))
    loop = np.quantile([stats.iqm(scores[r]) for r in idx], [0.025, 0.975])
    np.testing.assert_allclose(a[1:], loop)


def test_holm_matches_statsmodels():
    rng = np.random.default_rng(11)
    for m in (1, 2, 5, 17):
        p = rng.uniform(0, 0.1, size=m)
        p[0] = p[-1]  # a tie
        ours, rej = stats.holm(p)
        ref, ref_rej = stats.holm_statsmodels(p)
        np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-15)
        assert rej.tolist() == ref_rej.tolist()
