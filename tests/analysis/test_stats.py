"""Statistics: crossed-design contrasts, exact sign tests, onsets, Holm and IQM, by hand."""

import numpy as np
import pytest
import scipy.integrate
import scipy.stats

from swarmscale.analysis import stats

# --------------------------------------------------------------------------- crossed contrasts


def test_crossed_mean_hand_computed():
    # y[s, e] = seed + episode + interaction; S = 2, E = 3
    y = np.array([[1.0, 2.0, 6.0], [3.0, 2.0, 4.0]])
    # row means 3, 3 -> MS_seed = 3 * 0 / 1 = 0; column means 2, 2, 5 (grand 3)
    # episode part: var([2, 2, 5], ddof=1) = 3, / E = 1; seed part dropped (MS_S < MS_SE)
    res = stats.crossed_mean(y)
    assert res.estimate == pytest.approx(3.0)
    assert res.se == pytest.approx(1.0)
    assert res.df == pytest.approx(2.0)
    assert res.components["seeds"] == 0 and res.components["episodes"] == pytest.approx(1.0)
    # seeds only (E = 1): the ordinary t-test over seeds
    v = np.array([[0.1], [0.5], [0.3], [0.7]])
    one = stats.crossed_mean(v)
    ref = scipy.stats.ttest_1samp(v.ravel(), 0.0, alternative="greater")
    assert one.p_value("greater") == pytest.approx(ref.pvalue)
    assert one.df == pytest.approx(3.0)
    lo, hi = one.ci(0.95)
    np.testing.assert_allclose([lo, hi], scipy.stats.ttest_1samp(v.ravel(), 0.0)
                               .confidence_interval())


def test_crossed_mean_adds_seed_and_episode_parts():
    # additive seeds and episodes, no interaction: both parts, nothing subtracted away
    seeds = np.array([0.0, 1.0, 2.0])[:, None]
    eps = np.array([0.0, 0.5, 1.0, 1.5])[None, :]
    res = stats.crossed_mean(seeds + eps)
    # MS_S = E var(seed means) = 4 * 1 = 4, MS_SE = 0 -> seeds 4 / (3 * 4) = 1/3;
    # episodes var([0, .5, 1, 1.5]) / 4 = (5/12) / 4
    assert res.components["seeds"] == pytest.approx(1 / 3)
    assert res.components["episodes"] == pytest.approx(5 / 48)
    assert res.se == pytest.approx(np.sqrt(1 / 3 + 5 / 48))


def test_zero_variance_is_exact_and_bad_input_named():
    res = stats.crossed_mean(np.full((3, 4), -0.5))
    assert res.se == 0 and res.p_value("less") == 0.0 and res.p_value("greater") == 1.0
    assert stats.crossed_mean(np.zeros((3, 4))).p_value("less") == 1.0
    with pytest.raises(ValueError, match="NaN"):
        stats.crossed_mean(np.array([[1.0, np.nan], [2.0, 3.0]]))
    with pytest.raises(ValueError, match="shape"):
        stats.crossed_contrast([np.ones(4)])
    with pytest.raises(ValueError, match="sizes x episodes differ"):
        stats.crossed_contrast([np.ones((3, 4)), np.ones((3, 5))])
    with pytest.raises(ValueError, match="alternative"):
        res.p_value("bigger")


def test_slope_contrast_is_the_ols_slope():
    sizes = np.array([15.0, 18, 20, 22, 25, 29])
    design = stats.linear_design(sizes)
    c = stats.slope_contrast(design, 1) / sizes.std()
    y = 0.3 + 0.02 * sizes
    assert c @ y == pytest.approx(0.02)
    hinge = stats.linear_design(sizes, knot=20, quadratic=True)
    ch = stats.slope_contrast(hinge, 3)
    assert ch @ (1 + 0.01 * sizes + 0.001 * sizes ** 2) == pytest.approx(0.0, abs=1e-12)
    assert ch @ (0.05 * np.maximum(0, sizes - 20)) == pytest.approx(0.05)
    with pytest.raises(ValueError, match="more sizes than parameters"):
        stats.slope_contrast(stats.linear_design(sizes[:3], knot=20, quadratic=True), 3)


def test_shared_per_n_part_widens_the_trend_interval():
    """A wiggle every seed shares at each N is not a trend: the lack-of-fit part catches it."""
    rng = np.random.default_rng(0)
    sizes = np.arange(15.0, 31.0)
    design = stats.linear_design(sizes)
    c = stats.slope_contrast(design, 1) / sizes.std()
    wiggle = rng.normal(0, 0.05, size=sizes.size)
    y = wiggle[None, :, None] + rng.normal(0, 0.001, size=(8, sizes.size, 16))
    with_part = stats.crossed_contrast([y], c, design)
    without = stats.crossed_contrast([y], c)
    assert with_part.components["shared_n"] > 0
    assert with_part.se > 5 * without.se  # seeds agree, so only the shared part is honest
    # the estimate is the same either way
    assert with_part.estimate == pytest.approx(without.estimate)


def test_two_sample_is_welch_t_referred_to_behrens_fisher():
    """Without episode effects the statistic is Welch's t; its p-value is the Behrens-Fisher
    one (t_7 and t_2 parts weighted by their shares), checked by numerical integration."""
    rng = np.random.default_rng(1)
    a = rng.normal(1.0, 0.2, size=(8, 1))
    b = rng.normal(0.5, 0.4, size=(3, 1))
    res = stats.crossed_contrast([a, b])
    welch = scipy.stats.ttest_ind(a.ravel(), b.ravel(), equal_var=False)
    assert res.estimate == pytest.approx(a.mean() - b.mean())
    assert res.t == pytest.approx(welch.statistic)
    assert res.df == pytest.approx(welch.df)  # Satterthwaite, reported
    assert res.n_seeds == (8, 3) and res.method == "generalized t"
    v = np.array([tm.variance for tm in res.terms])
    c = np.sqrt(v / v.sum())
    assert [tm.df for tm in res.terms] == [7.0, 2.0]

    def bf_sf(t):
        f = lambda u: scipy.stats.t.pdf(u, 7) * scipy.stats.t.sf((t - c[0] * u) / c[1], 2)  # noqa: E731
        return scipy.integrate.quad(f, -np.inf, np.inf, limit=200)[0]

    assert res.p_value() == pytest.approx(2 * bf_sf(abs(res.t)), rel=2e-3)
    assert res.p_value() > welch.pvalue  # conservative where Welch with ~2 df is not
    lo, hi = res.ci(0.9)  # the interval inverts the same distribution
    assert res.p_value("two-sided", mu=lo) == pytest.approx(0.1, rel=1e-3)
    assert res.p_value("two-sided", mu=hi) == pytest.approx(0.1, rel=1e-3)


def test_generalized_reference_is_student_t_with_one_part():
    v = np.array([[0.1], [0.5], [0.3], [0.7]])
    one = stats.crossed_mean(v)
    assert one.method == "t"
    assert one.p_value("greater") == pytest.approx(scipy.stats.t.sf(one.t, 3))
    terms = (stats.VarianceTerm("seeds", 0.5, 3.0, 4),)
    assert stats.generalized_sf(1.2, terms) == pytest.approx(scipy.stats.t.sf(1.2, 3))
    with pytest.raises(ValueError, match="positive variance"):
        stats.generalized_sf(1.0, (stats.VarianceTerm("seeds", 0.0, 3.0, 4),))


def test_episode_effects_shared_by_two_policies_cancel():
    rng = np.random.default_rng(2)
    start = rng.normal(0, 1.0, size=(1, 32))  # large, but the same start for both policies
    a = 0.1 + start + rng.normal(0, 0.01, size=(8, 32))
    b = start + rng.normal(0, 0.01, size=(3, 32))
    res = stats.crossed_contrast([a, b])
    assert res.components["episodes"] < 1e-4
    assert res.p_value("greater") < 1e-4


def test_equivalence_p_is_two_one_sided_tests():
    v = np.array([[0.01], [-0.02], [0.015], [0.0], [-0.005], [0.01]])
    res = stats.crossed_mean(v)
    m = 0.05
    lower = scipy.stats.ttest_1samp(v.ravel(), -m, alternative="greater").pvalue
    upper = scipy.stats.ttest_1samp(v.ravel(), m, alternative="less").pvalue
    assert res.equivalence_p(m) == pytest.approx(max(lower, upper))
    assert res.equivalence_p(m) < 0.05 < res.equivalence_p(0.005)
    with pytest.raises(ValueError, match="margin"):
        res.equivalence_p(0.0)


def test_bootstrap_t_reads_p_and_ci_off_the_resampled_t():
    rng = np.random.default_rng(3)
    y = rng.normal(0.2, 0.3, size=(8, 32))
    boot = stats.crossed_bootstrap(y, np.random.default_rng(0), n_boot=999)
    plain = stats.crossed_mean(y)
    assert (boot.estimate, boot.se) == (plain.estimate, plain.se)
    assert boot.method == "bootstrap-t" and boot.min_p == pytest.approx(1e-3)
    t = boot.t
    want = (1 + np.sum(boot.null_t >= t)) / 1000
    assert boot.p_value("greater") == pytest.approx(want)
    assert boot.p_value("less") == pytest.approx((1 + np.sum(boot.null_t <= t)) / 1000)
    lo, hi = boot.ci(0.9)
    q = np.quantile(boot.null_t, [0.05, 0.95], method="inverted_cdf")
    assert (lo, hi) == pytest.approx((boot.estimate - q[1] * boot.se,
                                      boot.estimate - q[0] * boot.se))
    # close to the t interval on normal data
    assert (lo, hi) == pytest.approx(plain.ci(0.9), abs=0.02)
    again = stats.crossed_bootstrap(y, np.random.default_rng(0), n_boot=999)
    np.testing.assert_array_equal(again.null_t, boot.null_t)  # a seeded Generator: bit-identical


def test_bootstrap_t_is_skewed_where_the_starts_are():
    """Three starts fail for every seed: the resampled t has a long left tail (a low mean
    comes with a small spread), so the lower p is larger than the symmetric t's."""
    rng = np.random.default_rng(4)
    c = np.where(np.arange(32) < 3, 1.0, 0.0) - 3 / 32
    y = c[None, :] + rng.normal(0, 0.05, size=(8, 32))
    boot = stats.crossed_bootstrap(y, np.random.default_rng(1), n_boot=1999)
    assert scipy.stats.skew(boot.null_t) < -0.5
    assert np.quantile(boot.null_t, 0.05) < scipy.stats.t.ppf(0.05, 31) - 0.3


def test_seeds_needed_scales_the_seed_part():
    terms = (stats.VarianceTerm("seeds", 0.01, 7.0, 8),)
    res = stats.CrossedResult(estimate=0.1, se=0.1, df=7, n_seeds=(8,), n_episodes=32,
                              components={"seeds": 0.01, "episodes": 0.0, "shared_n": 0.0},
                              terms=terms)
    # se(S) = sqrt(0.08 / S); power Phi(0.1 / se - t_{.95, S-1}) >= 0.8:
    # S = 50: 2.500 < 0.8416 + 1.6766; S = 51: 2.525 >= 0.8416 + 1.6759
    assert res.seeds_needed(0.05) == 51
    assert res.seeds_needed(0.05, effect=0.2) < 20
    assert res.power_at(0.1, 0.05, 51) >= 0.8 > res.power_at(0.1, 0.05, 50)
    hopeless = stats.CrossedResult(0.1, 0.1, 7, (8,), 32, {"seeds": 0.0, "episodes": 0.01},
                                   (stats.VarianceTerm("episodes", 0.01, 31.0),))
    assert hopeless.seeds_needed(0.05) is None
    # equivalence: TOST at margin 0.1 with se(S) -> 2 Phi(0.1 / se - t_.95) - 1 >= 0.8
    need = res.seeds_needed(0.05, equivalence_margin=0.1)
    assert res.equivalence_power_at(0.1, 0.05, need) >= 0.8
    assert res.equivalence_power_at(0.1, 0.05, need - 1) < 0.8


# --------------------------------------------------------------------------- exact tests


def test_sign_test_and_floor():
    assert stats.sign_test(np.arange(1.0, 9.0), "greater").p_value == pytest.approx(1 / 256)
    assert stats.sign_test_floor(8) == pytest.approx(1 / 256)
    assert stats.sign_test_floor(8, two_sided=True) == pytest.approx(2 / 256)
    # 7 of 8 above: P(Binom(8, .5) >= 7) = 9 / 256
    x = np.array([-1.0, 1, 2, 3, 4, 5, 6, 7])
    assert stats.sign_test(x, "greater").p_value == pytest.approx(9 / 256)
    # ties dropped, inf counts on its side
    res = stats.sign_test(np.array([0.0, np.inf, 2.0]), "greater")
    assert res.n == 2 and res.p_value == pytest.approx(0.25)
    assert stats.sign_test(np.array([5.0, 6.0]), "less", mu=10).p_value == pytest.approx(0.25)
    # seeds needed: 2^-n <= 0.05 / 4 = 0.0125 -> n = 7
    assert stats.sign_test_seeds_needed(0.0125) == 7
    assert stats.sign_test_seeds_needed(0.05) == 5


def test_median_ci_exact_order_statistics():
    x = np.arange(1.0, 9.0)  # n = 8: j = 1 is the only interval with coverage >= 0.95
    med, lo, hi, cover = stats.median_ci_exact(x)
    assert (med, lo, hi) == (4.5, 1.0, 8.0)
    assert cover == pytest.approx(1 - 2 / 256)
    x20 = np.arange(20.0)  # n = 20: j = 6 (coverage 0.9586)
    _, lo, hi, cover = stats.median_ci_exact(x20)
    assert (lo, hi) == (5.0, 14.0) and cover == pytest.approx(0.9586, abs=1e-4)
    # too few values: the range, with its honest coverage
    _, lo, hi, cover = stats.median_ci_exact(np.array([3.0, 1.0]))
    assert (lo, hi, cover) == (1.0, 3.0, 0.5)
    med, _, hi, _ = stats.median_ci_exact(np.array([1.0, 2.0, np.inf]))
    assert med == 2.0 and hi == np.inf


# --------------------------------------------------------------------------- multiplicity


def test_holm_known_values():
    # sorted p: 0.01*3 = 0.03, 0.03*2 = 0.06, 0.04*1 = 0.04 -> monotone max: 0.03, 0.06, 0.06
    adj, rej = stats.holm([0.01, 0.04, 0.03])
    np.testing.assert_allclose(adj, [0.03, 0.06, 0.06])
    assert rej.tolist() == [True, False, False]
    adj, rej = stats.holm([0.01, np.nan, 0.04])
    np.testing.assert_allclose(adj, [0.02, np.nan, 0.04])
    assert rej.tolist() == [True, False, True]


def holm_statsmodels(p_values, alpha=0.05):
    """The oracle: statsmodels' ``multipletests(method="holm")`` itself."""
    from statsmodels.stats.multitest import multipletests

    reject, padj, _, _ = multipletests(np.asarray(p_values, float), alpha=alpha, method="holm")
    return padj, reject


@pytest.mark.slow
def test_holm_matches_statsmodels():
    rng = np.random.default_rng(11)
    for m in (1, 2, 5, 17):
        p = rng.uniform(0, 0.1, size=m)
        p[0] = p[-1]  # a tie
        ours, rej = stats.holm(p)
        ref, ref_rej = holm_statsmodels(p)
        np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-15)
        assert rej.tolist() == ref_rej.tolist()


# --------------------------------------------------------------------------- learning onset


def test_learning_onset_first_crossing_on_a_step():
    ep = np.arange(9.0, 300.0, 10.0)  # validation after episodes 9, 19, ..., 299
    v = np.where(ep < 95, 0.0, 1.0)  # first 1 at episode 99
    # smoothed (3 points) at 99 is (0 + 1 + 1) / 3 >= 0.5: the first point that holds
    assert stats.learning_onset(ep, v, window=50) == 99.0
    # a late dip does not move a first-crossing onset
    dip = v.copy()
    dip[(ep > 200) & (ep < 240)] = 0.0
    assert stats.learning_onset(ep, dip, window=50) == 99.0
    # an early blip that does not hold for the window is not the onset
    blip = v.copy()
    blip[2:4] = 1.0
    assert stats.learning_onset(ep, blip, window=50) == 99.0
    # nothing learned / learned too late to see the window: inf (censored)
    assert stats.learning_onset(ep, 1.0 - v, window=50) == np.inf
    late = np.where(ep < 280, 0.0, 1.0)
    assert stats.learning_onset(ep, late, window=50) == np.inf
    assert np.isnan(stats.learning_onset(ep[:3], v[:3]))
    with pytest.raises(ValueError, match="threshold"):
        stats.learning_onset(ep, v, threshold=1.5)
    with pytest.raises(ValueError, match="increasing"):
        stats.learning_onset(ep[::-1], v)
    np.testing.assert_array_equal(stats.learning_onsets(ep, np.vstack([v, dip])), [99.0, 99.0])


def test_detrended_sd():
    x = np.arange(10.0)
    assert stats.detrended_sd(x, 2 * x + 1) == pytest.approx(0.0, abs=1e-12)
    y = 2 * x + np.tile([1.0, -1.0], 5)
    res = y - np.polyval(np.polyfit(x, y, 1), x)
    assert stats.detrended_sd(x, y) == pytest.approx(np.sqrt(np.sum(res ** 2) / 8))
    assert np.isnan(stats.detrended_sd(x[:2], y[:2]))


# --------------------------------------------------------------------------- descriptive


def test_a12_hand_computed():
    # pairs x>y: (3,2) -> 1; ties: (2,2), (3,3) -> 2; A = (1 + 0.5*2) / 9 = 2/9
    assert stats.a12([1, 2, 3], [2, 3, 4]) == pytest.approx(2 / 9)
    assert stats.a12([5, 6], [1, 2]) == 1.0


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
    one = stats.iqm_bootstrap_ci(scores[:1], np.random.default_rng(0), n_boot=50)
    assert one[0] == one[1] == one[2]
    with pytest.raises(ValueError, match="2-D"):
        stats.iqm_bootstrap_ci(np.ones(5), np.random.default_rng(0))
    with pytest.raises(ValueError, match="n_boot"):
        stats.iqm_bootstrap_ci(scores, np.random.default_rng(0), n_boot=0)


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


def test_mean_bootstrap():
    rng = np.random.default_rng(3)
    mean, lo, hi = stats.mean_bootstrap_ci(np.arange(10.0), rng, 200)
    assert mean == 4.5 and lo < 4.5 < hi
    m, lo, hi = stats.mean_bootstrap_ci(np.ones((4, 5)), np.random.default_rng(0), 20)
    assert m.shape == (5,) and np.all(lo == 1) and np.all(hi == 1)
