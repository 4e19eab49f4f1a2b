"""Calibration: every claim test on synthetic null tables, and its power on a planted effect.

Each test draws >= 400 repetitions from a named design with fixed Generator
seeds, calls the same array-level function the claims driver calls
(``swarmscale.analysis.claim_tests`` cores, ``swarmscale.analysis.stats``), and checks that the
false-positive rate at alpha = 0.05 is at most 0.07 and that the power on a
planted effect of the stated size is at least 0.8. Sizes are the paper's
(N = 15..30, 32 paired episodes, 8 seeds; ablations 3 seeds).

Noise components of the evaluation designs, y[s, n, e] (s seed, n size, e episode):

* ``seed``: a per-seed offset u_s and a per-seed slope v_s (x_n = n - mean n);
* ``start``: a per-episode start effect c_e and a per-episode slope g_e, shared by
  every seed and N (paired start centres) and, between policies, by both;
* ``shared_n``: w_n, shared by every seed and episode at one size (what made Page's
  test and the hinge MixedLM reject 9-22% of nulls);
* ``seed_n``, ``start_n``: the seed x N and episode x N interactions;
* ``noise``: independent per (s, n, e).
"""

from __future__ import annotations

import numpy as np
import pytest

from swarmscale.analysis import claim_tests, stats

SIZES = np.arange(15.0, 31.0)
X = SIZES - SIZES.mean()
ALPHA = 0.05
REPS = 400
MAX_FPR = 0.07
MIN_POWER = 0.8

MIXED = dict(seed=0.08, seed_slope=0.004, start=0.15, start_slope=0.002, shared_n=0.015,
             seed_n=0.01, start_n=0.015, noise=0.05)
"""Every component at once, at magnitudes like the paper study's terminal distance (m)."""
SHARED_N = dict(seed=0.08, seed_slope=0.0005, start=0.15, shared_n=0.04, noise=0.02)
"""A large shared per-N wiggle and seeds that agree: the case the old tests failed."""
START_SLOPES = dict(start=0.15, start_slope=0.006, seed_slope=0.0005, noise=0.05)
"""Starts that tilt the curve, shared by every seed: invisible in the spread between seeds."""


def _cube(rng, seeds, design, curve=None, episodes=32):
    """y (seeds, sizes, episodes) from the named components, plus a fixed ``curve`` (sizes,)."""
    j = SIZES.size
    d = dict(design)

    def g(key, shape):
        return rng.normal(0.0, d.get(key, 0.0), shape)

    y = (g("seed", (seeds, 1, 1)) + g("seed_slope", (seeds, 1, 1)) * X[None, :, None]
         + g("start", (1, 1, episodes)) + g("start_slope", (1, 1, episodes)) * X[None, :, None]
         + g("shared_n", (1, j, 1)) + g("seed_n", (seeds, j, 1)) + g("start_n", (1, j, episodes))
         + g("noise", (seeds, j, episodes)))
    return y if curve is None else y + np.asarray(curve)[None, :, None]


def _rate(draw, reps=REPS, seed=0):
    rng = np.random.default_rng(seed)
    return float(np.mean([draw(rng) for _ in range(reps)]))


# ---------------------------------------------------------------- trend over N (b, f, g)


@pytest.mark.parametrize("design", [MIXED, SHARED_N, START_SLOPES],
                         ids=["mixed", "shared_n", "start_slopes"])
def test_trend_over_n_null_and_power(design):
    """Null: no slope. Power: a slope of 0.01 m per agent (0.15 m over N = 15..30)."""
    def null(rng):
        return claim_tests.slope_result([_cube(rng, 8, design)], SIZES).p_value("greater") < ALPHA

    def planted(rng):
        y = _cube(rng, 8, design, curve=0.01 * X)
        return claim_tests.slope_result([y], SIZES).p_value("greater") < ALPHA

    assert _rate(null, reps=1000) <= MAX_FPR  # true rates 0.047-0.051 (4000 repetitions)
    assert _rate(planted, seed=1) >= MIN_POWER


def test_difference_to_greedy_null_and_power():
    """Design: greedy is deterministic and shares the starts and the geometry (a rising floor)
    with dgql; dgql adds seed effects. Null: dgql's slope = greedy's. Power: dgql rises
    0.01 m per agent faster."""
    def diff(rng, extra):
        geometry = 0.006 * X + rng.normal(0, 0.015, SIZES.size)  # shared by both policies
        start = rng.normal(0, 0.15, (1, 1, 32))
        greedy = geometry[None, :, None] + start + rng.normal(0, 0.02, (1, SIZES.size, 32))
        dgql = (greedy + _cube(rng, 8, dict(seed=0.08, seed_slope=0.004, noise=0.05),
                               curve=extra * X))
        return claim_tests.slope_result([dgql - greedy], SIZES).p_value("greater") < ALPHA

    assert _rate(lambda r: diff(r, 0.0)) <= MAX_FPR
    assert _rate(lambda r: diff(r, 0.01), seed=1) >= MIN_POWER


# --------------------------------------------------------------------------- acceleration (d)


@pytest.mark.parametrize("design", [MIXED, SHARED_N], ids=["mixed", "shared_n"])
def test_acceleration_null_is_a_smooth_convex_curve(design):
    """Null: a convex quadratic (0.0005 m / agent^2, slope -0.0075 at N = 15 to +0.0075 at 30),
    no kink. Power (MIXED): a slope change of 0.03 m per agent at N = 20 on top of it. Under
    SHARED_N (a 0.04 m wiggle at every N) the same kink has power ~0.33: the test then
    honestly says the data cannot decide, and only its null is checked."""
    convex = 0.0005 * X ** 2

    def null(rng):
        y = _cube(rng, 8, design, curve=convex)
        return claim_tests.hinge_result([y], SIZES, 20).p_value("greater") < ALPHA

    def planted(rng):
        y = _cube(rng, 8, design, curve=convex + 0.03 * np.maximum(0, SIZES - 20))
        return claim_tests.hinge_result([y], SIZES, 20).p_value("greater") < ALPHA

    assert _rate(null) <= MAX_FPR
    if design is MIXED:
        assert _rate(planted, seed=1) >= MIN_POWER


# --------------------------------------------------------------------------- per N (a, c, h)


def test_per_n_intersection_union_least_favourable_null():
    """Design: seed and start effects at one size; the claim holds strongly at 15 sizes and is
    exactly null at one, the least favourable configuration of an intersection-union test.
    Power: a difference of -0.15 m at every N (all 16 sizes must pass)."""
    def iu(rng, last):
        shift = np.full(SIZES.size, -1.0)
        shift[-1] = last
        y = _cube(rng, 8, dict(seed=0.08, start=0.15, start_n=0.03, noise=0.05), curve=shift)
        return max(stats.crossed_mean(y[:, j, :]).p_value("less")
                   for j in range(SIZES.size)) < ALPHA

    assert _rate(lambda r: iu(r, 0.0)) <= MAX_FPR

    def planted(rng):
        y = _cube(rng, 8, dict(seed=0.08, start=0.15, start_n=0.03, noise=0.05),
                  curve=np.full(SIZES.size, -0.15))
        return max(stats.crossed_mean(y[:, j, :]).p_value("less")
                   for j in range(SIZES.size)) < ALPHA

    assert _rate(planted, seed=1) >= MIN_POWER


def test_near_zero_counts_null():
    """Design: skewed counts (Poisson with a per-seed and per-start rate) whose mean is exactly
    the threshold 1.0. Power: a mean rate of 0.5."""
    def draw(rng, mean):
        rate = mean * np.exp(rng.normal(0, 0.3, (8, 1)) + rng.normal(0, 0.3, (1, 32)) - 0.09)
        y = rng.poisson(rate).astype(float) - 1.0
        return stats.crossed_mean(y).p_value("less") < ALPHA

    assert _rate(lambda r: draw(r, 1.0)) <= MAX_FPR
    assert _rate(lambda r: draw(r, 0.5), seed=1) >= MIN_POWER


# ------------------------------------------------ two learned policies (h2, i, ablations)


def test_two_algorithms_8_vs_3_seeds_null_and_power():
    """Design: two identical algorithms, 8 vs 3 seeds, seed spread 0.15 m, shared starts (the
    design where episode-level tests said 'different' in 49-72% of cases). Power: a 0.5 m
    difference. Welch's df with 8 vs 3 seeds runs slightly liberal (about 0.062 for plain
    Welch on seed means), so this null uses 2000 repetitions to estimate it precisely."""
    def draw(rng, delta):
        start = rng.normal(0, 0.15, (1, 32))
        a = start + rng.normal(0, 0.15, (8, 1)) + rng.normal(0, 0.05, (8, 32))
        b = start + delta + rng.normal(0, 0.15, (3, 1)) + rng.normal(0, 0.05, (3, 32))
        return stats.crossed_contrast([a, b]).p_value() < ALPHA

    assert _rate(lambda r: draw(r, 0.0), reps=2000) <= MAX_FPR
    assert _rate(lambda r: draw(r, 0.5), seed=1) >= MIN_POWER


def test_slope_difference_8_vs_3_seeds_null_and_power():
    """Design: MIXED for both variants, with the start and shared per-N parts common to both.
    Null: equal slopes. Power: the variant's slope is 0.012 m per agent smaller."""
    def draw(rng, delta):
        shared = _cube(rng, 1, dict(start=0.15, start_slope=0.002, shared_n=0.015))
        a = shared + _cube(rng, 3, dict(seed=0.08, seed_slope=0.004, noise=0.05),
                           curve=-delta * X)
        b = shared + _cube(rng, 8, dict(seed=0.08, seed_slope=0.004, noise=0.05))
        return claim_tests.slope_result([a, b], SIZES).p_value("less") < ALPHA

    assert _rate(lambda r: draw(r, 0.0)) <= MAX_FPR
    assert _rate(lambda r: draw(r, 0.012), seed=1) >= MIN_POWER


# --------------------------------------------------------------------------- training (e1-e5)

VAL_EPISODES = np.arange(9.0, 1000.0, 10.0)  # greedy validation after every 10 episodes


def _oscillating_curves(rng, seeds=8, centre=70.0, spread=10.0):
    """Validation curves rising at a known onset (sigmoid centre, per seed ~ N(centre, spread)),
    with noise and deep late oscillations (dips below half-way, random phase per seed)."""
    onsets = rng.normal(centre, spread, seeds)
    ep = VAL_EPISODES[None, :]
    curve = -100 + 80 / (1 + np.exp(-(ep - onsets[:, None]) / 8))
    phase = rng.uniform(0, 150, (seeds, 1))
    dips = (ep > 300) & (((ep + phase) % 150) < 30)
    curve = curve - 50 * dips + rng.normal(0, 6, curve.shape)
    return curve, onsets


def test_onset_recovery_on_the_oscillating_design():
    """True onset near 70 with late oscillations: the first-crossing estimator's median error
    is at most 25 episodes (the last-dip estimator it replaces gave ~626)."""
    rng = np.random.default_rng(0)
    errors = []
    for _ in range(50):
        curves, truth = _oscillating_curves(rng)
        est = stats.learning_onsets(VAL_EPISODES, curves, window=50)
        errors.append(np.abs(est - truth))
    assert np.median(np.concatenate(errors)) <= 25


def test_onset_tost_null_at_the_band_edge_and_power():
    """Null: per-seed onsets with median exactly at the band's upper edge (175); 8 seeds.
    Power: all onsets near 70 with the oscillating design, band [25, 175]."""
    def null(rng):
        onsets = 175 + rng.normal(0, 30, 8)
        return claim_tests.onset_tost(onsets, 25, 175)[0] < ALPHA

    def planted(rng):
        curves, _ = _oscillating_curves(rng)
        onsets = stats.learning_onsets(VAL_EPISODES, curves, window=50)
        return claim_tests.onset_tost(onsets, 25, 175)[0] < ALPHA

    assert _rate(null) <= MAX_FPR
    assert _rate(planted, reps=REPS // 4, seed=1) >= MIN_POWER


def _ar1(rng, seeds, n, phi=0.9, sd=1.0):
    e = rng.normal(0, sd, (seeds, n))
    out = np.empty_like(e)
    out[:, 0] = e[:, 0] / np.sqrt(1 - phi ** 2)
    for t in range(1, n):
        out[:, t] = phi * out[:, t - 1] + e[:, t]
    return out


def test_trend_over_episodes_null_with_autocorrelated_curves():
    """Null: AR(1) training curves (phi 0.9) with a per-seed offset, no trend, 8 seeds x 300
    episodes. Power: a rise of 3 SD over training."""
    ep = np.arange(300.0)

    def draw(rng, rise):
        y = _ar1(rng, 8, 300) + rng.normal(0, 1, (8, 1)) + rise * ep / 300
        rhos = claim_tests.per_seed_rho(ep, y)
        return stats.sign_test(rhos, "greater").p_value < ALPHA

    assert _rate(lambda r: draw(r, 0.0)) <= MAX_FPR
    assert _rate(lambda r: draw(r, 3.0 * 2.3), seed=1) >= MIN_POWER


def test_variability_shrinks_null_and_power():
    """Null: AR(1) validation curves with constant variability and a rising mean (learning
    without a change in spread), 8 seeds x 100 points. Power: the late SD is a third of the
    mid-training SD."""
    ep = VAL_EPISODES
    n = ep.size
    mid, late = slice(40, 60), slice(80, 100)

    def draw(rng, late_scale):
        y = _ar1(rng, 8, n, phi=0.5) + 0.02 * ep
        y[:, late] = 0.02 * ep[late] + late_scale * (y[:, late] - 0.02 * ep[late])
        r = claim_tests.sd_log_ratios(ep, y, mid, late)
        return stats.sign_test(r, "less").p_value < ALPHA

    assert _rate(lambda r: draw(r, 1.0)) <= MAX_FPR
    assert _rate(lambda r: draw(r, 1 / 3), seed=1) >= MIN_POWER
