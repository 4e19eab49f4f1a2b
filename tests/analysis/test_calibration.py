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

Designs added for the verdict layer (each named in its test's docstring): starts that fail
for every seed (a tenth of the starts 1 m worse), starts that fail for one policy only,
per-start heavy tails (t with 3 df), skewed starts (lognormal), overdispersed counts
(negative binomial per seed and start) at the threshold, one bad seed (one seed with 12x the
spread), 3 vs 8 seeds with 3x the spread either way (also at alpha = 0.01, the tail Holm
uses), a fixed policy under the study's epsilon schedule, learning onsets inside the
mid-training window and near episode 800, and the "learner 0.005 m/agent worse than greedy,
one diverged seed" design of the verdict review. Powers are checked at the effect
``config/claims.yaml`` states (``min_effect``, ``margin``), at the seeds the planner
(:mod:`swarmscale.analysis.power`, fed the design's variance) gives for power 0.9: the
simulated power must reach 0.8 there, which shows both that the test can reach its stated
effect and that the planning figure in ``claims.parquet`` is not optimistic by more than that.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from swarmscale.analysis import claim_tests, claims, power, robust, stats

pytestmark = pytest.mark.slow  # each test simulates >= 400 studies: make test, not test-fast

CLAIMS = {c["id"]: c for c in claims.load_claims(
    Path(__file__).resolve().parents[2] / "config" / "claims.yaml")}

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


def _per_n_p(y, rng, alternative, n_boot=199):
    return claim_tests.per_n_result(y, None, rng, n_boot).p_value(alternative)


def test_per_n_intersection_union_least_favourable_null():
    """Design: seed and start effects at one size; the claim holds strongly at 15 sizes and is
    exactly null at one, the least favourable configuration of an intersection-union test.
    Power: a difference of -0.15 m at every N (all 16 sizes must pass). The per-N test is the
    claims' own (two-way bootstrap-t; 199 resamples here, resolution 0.005)."""
    design = dict(seed=0.08, start=0.15, start_n=0.03, noise=0.05)

    def iu_p(rng, y):
        return max(r.p_value("less") for r in stats.crossed_bootstrap_per_size(y, rng, 199))

    def iu(rng, last):
        shift = np.full(SIZES.size, -1.0)
        shift[-1] = last
        return iu_p(rng, _cube(rng, 8, design, curve=shift)) < ALPHA

    assert _rate(lambda r: iu(r, 0.0)) <= MAX_FPR

    def planted(rng):
        return iu_p(rng, _cube(rng, 8, design, curve=np.full(SIZES.size, -0.15))) < ALPHA

    assert _rate(planted, seed=1) >= MIN_POWER


def _skewed(rng, name, seeds=8, episodes=32):
    """One size's (seeds, episodes) array of a null design with mean exactly 0 (named above)."""
    seed = rng.normal(0, 0.08, (seeds, 1))
    noise = rng.normal(0, 0.05, (seeds, episodes))
    if name == "starts_fail_every_seed":   # a tenth of the starts 1 m worse, for every seed
        start = np.where(rng.random(episodes) < 0.1, 1.0, 0.0) - 0.1
        return seed + start[None] + rng.normal(0, 0.1, (1, episodes)) + noise
    if name == "starts_fail_one_policy":   # the same, in the difference dgql - reference
        fail = np.where(rng.random(episodes) < 0.1, 1.0, 0.0)
        dgql = seed + fail[None] + rng.normal(0, 0.1, (1, episodes)) + noise
        ref = np.full((1, episodes), 0.1)  # the reference's per-episode mean
        return dgql - ref
    if name == "heavy_tailed_starts":      # t with 3 df per start
        return seed + 0.1 * rng.standard_t(3, (1, episodes)) + noise
    if name == "skewed_starts":            # lognormal per start, centred
        c = rng.lognormal(0.0, 0.5, (1, episodes))
        return seed + 0.2 * (c - np.exp(0.125)) + noise
    if name == "overdispersed_counts":     # negative binomial, mean 1 = the threshold
        rate = (rng.gamma(4, 0.25, (seeds, 1)) * rng.gamma(0.5, 2.0, (1, episodes))
                * rng.gamma(1.0, 1.0, (seeds, episodes)))
        return rng.poisson(rate) - 1.0
    if name == "one_bad_seed":             # one seed with 12x the spread of the others
        seed[0] = rng.normal(0, 1.0)
        return seed + rng.normal(0, 0.15, (1, episodes)) + noise
    raise KeyError(name)


SKEWED = ["starts_fail_every_seed", "starts_fail_one_policy", "heavy_tailed_starts",
          "skewed_starts", "overdispersed_counts", "one_bad_seed"]


@pytest.mark.parametrize("design", SKEWED)
def test_per_n_keeps_its_level_under_skew(design):
    """Every named skewed null, both one-sided tails at alpha = 0.05 (the t-test with
    Satterthwaite's df rejected 10-16% in the lower tail of the first, second and fifth)."""
    for alternative in ("less", "greater"):
        def draw(rng, alternative=alternative):
            return _per_n_p(_skewed(rng, design), rng, alternative, n_boot=499) < ALPHA
        assert _rate(draw, seed=3) <= MAX_FPR, alternative


def _terms(seed_var, seeds, episode_var, episodes=32):
    """A CrossedResult holding a design's true variance parts (for the planner)."""
    v_s, v_e = seed_var / seeds, episode_var / episodes
    return stats.CrossedResult(0.0, float(np.sqrt(v_s + v_e)), 30.0, (seeds,), episodes,
                               {"seeds": v_s, "episodes": v_e, "shared_n": 0.0},
                               (stats.VarianceTerm("seeds", v_s, seeds - 1.0, seeds),
                                stats.VarianceTerm("episodes", v_e, episodes - 1.0)))


def test_per_n_power_at_the_stated_effect_with_the_planned_seeds():
    """a1's stated effect (0.1 m, one goal radius) under seed 0.08 / start 0.15 / noise 0.05 m
    at one N: at the planner's seeds for power 0.9, the claims' per-N test has power >= 0.8;
    and the planner's power agrees with the simulated one within 0.05 at 6, 9 and 12 seeds."""
    effect = CLAIMS["a1_functional_vs_random"]["min_effect"]
    design = dict(seed=0.08, start=0.15, noise=0.05)
    truth = _terms(0.08 ** 2 + 0.05 ** 2 / 32, 8, 0.15 ** 2 + 0.05 ** 2 / 8)
    need = truth.seeds_needed(ALPHA, power=0.9, effect=effect)
    assert 8 <= need <= 20

    def draw(rng, seeds):
        y = _cube(rng, seeds, design)[:, 0, :] - effect
        return _per_n_p(y, rng, "less", n_boot=499) < ALPHA

    assert _rate(lambda r: draw(r, need), seed=4) >= MIN_POWER
    for seeds in (6, 9, 12):
        sim = _rate(lambda r, s=seeds: stats.crossed_mean(
            _cube(r, s, design)[:, 0, :] - effect).p_value("less") < ALPHA, seed=seeds)
        assert abs(sim - truth.power_at(effect, ALPHA, seeds)) <= 0.05, seeds


def test_sparse_counts_keep_their_power():
    """Near-zero counts (Poisson 0.1 per episode, a good policy) against the threshold 1: the
    bootstrap-t must still reject at alpha / 16 (every size of c1); a resample that misses all
    the non-zero cells may not make it powerless."""
    def draw(rng):
        y = rng.poisson(0.1, (8, 32)).astype(float) - 1.0
        return _per_n_p(y, rng, "less", n_boot=1999) < ALPHA / 16

    assert _rate(draw, seed=5) >= 0.95


def test_near_zero_counts_null():
    """Design: skewed counts (Poisson with a per-seed and per-start rate) whose mean is exactly
    the threshold 1.0. Power: a mean rate of 0.5."""
    def draw(rng, mean):
        rate = mean * np.exp(rng.normal(0, 0.3, (8, 1)) + rng.normal(0, 0.3, (1, 32)) - 0.09)
        y = rng.poisson(rate).astype(float) - 1.0
        return _per_n_p(y, rng, "less") < ALPHA

    assert _rate(lambda r: draw(r, 1.0)) <= MAX_FPR
    assert _rate(lambda r: draw(r, 0.5), seed=1) >= MIN_POWER


# ------------------------------------------------ two learned policies (h2, i, ablations)


@pytest.mark.parametrize("spread_small,spread_large", [(0.15, 0.15), (0.45, 0.15),
                                                       (0.15, 0.45)],
                         ids=["equal", "3x_in_3_seeds", "3x_in_8_seeds"])
def test_two_algorithms_3_vs_8_seeds_keep_the_level_in_the_holm_tail(spread_small, spread_large):
    """Design: two identical algorithms, 3 vs 8 seeds, seed spreads equal or 3x apart either
    way, shared starts. Welch-Satterthwaite rejected 0.068 at alpha = 0.05 and 0.027 at 0.01
    (2.7x) when the 3-seed group had the larger spread; the generalised (Behrens-Fisher) t
    keeps both: at most 0.07 at 0.05 and 0.014 at 0.01 (2000 repetitions)."""
    def p(rng):
        start = rng.normal(0, 0.15, (1, 32))
        a = start + rng.normal(0, spread_small, (3, 1)) + rng.normal(0, 0.05, (3, 32))
        b = start + rng.normal(0, spread_large, (8, 1)) + rng.normal(0, 0.05, (8, 32))
        return claim_tests.per_n_result(a, b, rng, 0).p_value()

    rng = np.random.default_rng(6)
    ps = np.array([p(rng) for _ in range(2000)])
    assert np.mean(ps < 0.05) <= MAX_FPR
    assert np.mean(ps < 0.01) <= 0.014


def test_two_algorithms_power_at_the_stated_effect():
    """h2's stated effect (0.1 m) between two learned variants with 0.15 m seed spread: at the
    planner's seeds per group for power 0.9 (two-sided), the generalised t has power >= 0.8."""
    effect = CLAIMS["h2_dgql_vs_mlp"]["min_effect"]

    def pair(rng, n, delta):
        start = rng.normal(0, 0.15, (1, 32))
        a = start + delta + rng.normal(0, 0.15, (n, 1)) + rng.normal(0, 0.05, (n, 32))
        b = start + rng.normal(0, 0.15, (n, 1)) + rng.normal(0, 0.05, (n, 32))
        return a, b

    v = (0.15 ** 2 + 0.05 ** 2 / 32) / 8
    truth = stats.CrossedResult(0.0, 1.0, 30.0, (8, 8), 32, {},
                                (stats.VarianceTerm("seeds", v, 7.0, 8),
                                 stats.VarianceTerm("seeds", v, 7.0, 8),
                                 stats.VarianceTerm("episodes", 2 * 0.05 ** 2 / 8 / 32, 31.0)))
    need = truth.seeds_needed(ALPHA, power=0.9, effect=effect, two_sided=True)
    assert need is not None and need > 8

    def draw(rng):
        a, b = pair(rng, need, effect)
        return claim_tests.per_n_result(a, b, rng, 0).p_value() < ALPHA

    assert _rate(draw, seed=8) >= MIN_POWER


@pytest.mark.parametrize("spread", [1.0, 3.0], ids=["equal", "3x_in_3_seeds"])
def test_slope_difference_3_vs_8_seeds_null_and_power(spread):
    """Design: MIXED for both variants, with the start and shared per-N parts common to both;
    the 3-seed variant's seed slopes spread 1x or 3x as much. Null: equal slopes, at most 0.07
    at alpha = 0.05 and 0.014 at 0.01. Power (equal spreads): the variant's slope is 0.012 m
    per agent smaller."""
    def draw(rng, delta):
        shared = _cube(rng, 1, dict(start=0.15, start_slope=0.002, shared_n=0.015))
        a = shared + _cube(rng, 3, dict(seed=0.08, seed_slope=0.004 * spread, noise=0.05),
                           curve=-delta * X)
        b = shared + _cube(rng, 8, dict(seed=0.08, seed_slope=0.004, noise=0.05))
        return claim_tests.slope_result([a, b], SIZES).p_value("less")

    rng = np.random.default_rng(0)
    ps = np.array([draw(rng, 0.0) for _ in range(1000)])
    assert np.mean(ps < ALPHA) <= MAX_FPR and np.mean(ps < 0.01) <= 0.014
    if spread == 1.0:
        assert _rate(lambda r: draw(r, 0.012) < ALPHA, seed=1) >= MIN_POWER


# ------------------------------------------------------------ geometry as a finding (b, d, f, g)


def _geometry_pair(rng, seeds, extra, bad_seed=False):
    """dgql and greedy over N: a shared geometric rise (0.006 m/agent) and starts; dgql adds
    seed effects and ``extra`` m/agent of its own. ``bad_seed``: seed 0 diverged (+0.9 m and
    its own slope, 3x the others' spread). Returns (dgql, greedy) cubes."""
    geometry = 0.006 * X + rng.normal(0, 0.015, SIZES.size)
    start = rng.normal(0, 0.15, (1, 1, 32))
    greedy = geometry[None, :, None] + start + rng.normal(0, 0.02, (1, SIZES.size, 32))
    own = _cube(rng, seeds, dict(seed=0.08, seed_slope=0.004, noise=0.05), curve=extra * X)
    if bad_seed:
        own[0] += 0.9 + rng.normal(0, 0.012) * X[:, None]
    return greedy + own, greedy


def _geometry_verdict(dgql, greedy, margin, alpha=ALPHA):
    """The claims layer's verdict for one task, unadjusted (Holm only makes it rarer)."""
    claim = claim_tests.slope_result([dgql], SIZES)
    control = claim_tests.slope_result([greedy], SIZES)
    diff = claim_tests.slope_result([dgql - greedy], SIZES)
    if not claim.p_value("greater") < alpha:
        return "not significant"
    return claims.geometry_verdict(control.p_value("greater") < alpha,
                                   diff.p_value("greater") < alpha,
                                   diff.p_value("less") < alpha,
                                   diff.equivalence_p(margin) < alpha)


def test_equivalence_at_the_margin_is_a_null():
    """Null: the difference to greedy is exactly +margin or -margin (b's 0.0019 m/agent), 8 seeds:
    'equivalent' at most 7% of the time at each edge."""
    margin = CLAIMS["b_distance_increases_with_n"]["margin"]
    for edge in (margin, -margin):
        def draw(rng, edge=edge):
            dgql, greedy = _geometry_pair(rng, 8, edge)
            return claim_tests.slope_result([dgql - greedy], SIZES).equivalence_p(margin) < ALPHA
        assert _rate(draw, seed=2) <= MAX_FPR


def test_a_learner_worse_than_greedy_is_not_explained_by_geometry():
    """The review's design: dgql degrades 0.005 m/agent faster than greedy, one of 8 seeds
    diverged. The old rule (greedy significant, difference not) read 'explained by geometry'
    about a third of the time; the equivalence rule must stay at or below 5%."""
    margin = CLAIMS["b_distance_increases_with_n"]["margin"]

    def draw(rng):
        dgql, greedy = _geometry_pair(rng, 8, 0.005, bad_seed=True)
        return _geometry_verdict(dgql, greedy, margin) == "explained by geometry"

    assert _rate(draw, seed=3) <= 0.05


def test_equivalence_power_at_the_planned_seeds():
    """Truth: dgql degrades exactly as greedy does (geometry only). At the seeds the planner
    gives for power 0.9 at b's margin (variance parts from a 128-seed pilot), 'explained by
    geometry' is reached at least 80% of the time."""
    margin = CLAIMS["b_distance_increases_with_n"]["margin"]
    dgql, greedy = _geometry_pair(np.random.default_rng(11), 128, 0.0)
    need = claim_tests.slope_result([dgql - greedy], SIZES).seeds_needed(
        ALPHA, power=0.9, equivalence_margin=margin)
    assert need is not None and 8 < need < 128  # 8 seeds are not enough for this margin

    def draw(rng):
        d, g = _geometry_pair(rng, need, 0.0)
        return _geometry_verdict(d, g, margin) == "explained by geometry"

    assert _rate(draw, seed=4) >= MIN_POWER


def test_robust_companion_sign_test_on_per_seed_slopes():
    """Null: no slope, one diverged seed of 8 (offset 0.9 m, 3x the slope spread): the sign
    test on per-seed slopes keeps its level. Power: every seed rises by b's 0.0019 m/agent
    with the MIXED seed-slope spread scaled to 0.0005."""
    c = stats.slope_contrast(stats.linear_design(SIZES), 1) / SIZES.std()

    def draw(rng, slope, spread):
        y = _cube(rng, 8, dict(seed=0.08, seed_slope=spread, noise=0.05), curve=slope * X)
        y[0] += 0.9 + rng.normal(0, 3 * spread) * X[:, None]
        v = claim_tests.per_seed_contrast(y, c)
        return robust.sign_companion(v).p_value("greater") < ALPHA

    assert _rate(lambda r: draw(r, 0.0, 0.004)) <= MAX_FPR
    assert _rate(lambda r: draw(r, 0.0019, 0.0005), seed=1) >= MIN_POWER


def test_diverged_seed_rule_false_flags_and_detection():
    """The claims.yaml rule on 8 seeds' mean terminal distance at N_train. Null: seeds spread
    normally (0.05 m) or right-skewed (lognormal) around 0.2 m: any seed flagged at most 7% of
    runs. Planted: one seed ends 0.9 m farther (the study's seed 3): flagged >= 80%."""
    rule = claims.load_seed_rule(Path(__file__).resolve().parents[2] / "config" / "claims.yaml")

    def flag(values):
        return robust.diverged_seeds(values, rule.threshold, rule.min_gap, rule.direction)

    assert _rate(lambda r: flag(0.2 + r.normal(0, 0.05, 8)).any()) <= MAX_FPR
    assert _rate(lambda r: flag(0.1 + 0.1 * r.lognormal(0, 0.5, 8)).any(), seed=1) <= MAX_FPR

    def planted(rng):
        v = 0.2 + rng.normal(0, 0.05, 8)
        v[3] += 0.9
        f = flag(v)
        return bool(f[3]) and f.sum() == 1

    assert _rate(planted, seed=2) >= MIN_POWER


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
    """Stationary AR(1) rows: x_0 ~ N(0, sd^2 / (1 - phi^2)), x_t = phi x_{t-1} + e_t."""
    e = rng.normal(0, sd, (seeds, n))
    e[:, 0] /= np.sqrt(1 - phi ** 2)
    return scipy.signal.lfilter([1.0], [1.0, -phi], e, axis=1)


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


def _epsilon(episodes):
    """The study's schedule (Table 2): max(0.01, exp(-1e-3 e))."""
    return np.maximum(0.01, np.exp(-1e-3 * episodes))


def test_effective_learning_ignores_epsilon():
    """Design: a fixed policy under the study's epsilon schedule, 8 seeds x 1000 episodes. Its
    training return mixes the greedy and the random return by epsilon (rising from 1.0 to
    0.37 at episode 1000) with AR(1) noise; its greedy validation return from fixed starts is
    flat plus AR(1) noise. The observation row (training return) reads a rise almost always,
    which is why it is no evidence of learning; the inference row (validation return) keeps
    its level. Power of the inference: validation curves that rise as a sigmoid (onset ~300)."""
    ep = np.arange(1000.0)
    val_ep = VAL_EPISODES

    def fixed(rng):
        train = -20 - 60 * _epsilon(ep)[None, :] + 3 * _ar1(rng, 8, ep.size)
        val = -20 + 3 * _ar1(rng, 8, val_ep.size, phi=0.5)
        obs = stats.sign_test(claim_tests.per_seed_rho(ep, train), "greater").p_value < ALPHA
        inf = stats.sign_test(claim_tests.per_seed_rho(val_ep, val), "greater").p_value < ALPHA
        return obs, inf

    rng = np.random.default_rng(0)
    runs = np.array([fixed(rng) for _ in range(REPS)])
    assert runs[:, 0].mean() >= 0.9  # the confound the split is for
    assert runs[:, 1].mean() <= MAX_FPR

    def learned(rng):
        onset = rng.normal(300, 60, (8, 1))
        val = -80 + 60 / (1 + np.exp(-(val_ep[None, :] - onset) / 40)) + 8 * _ar1(
            rng, 8, val_ep.size, phi=0.5)
        return stats.sign_test(claim_tests.per_seed_rho(val_ep, val), "greater").p_value < ALPHA

    assert _rate(learned, seed=1) >= MIN_POWER


def _val_curves(rng, onset=None, drift=0.0, late_scale=1.0, seeds=8, height=8.0, scale=15.0):
    """Greedy validation curves (100 points, every 10 episodes): AR(1) noise (phi 0.5, SD
    ~1.15, the point-to-point noise) around a level that rises by ``height`` at ``onset``
    (a sigmoid of ``scale`` episodes, per-seed jitter 10) or drifts linearly; the late
    window's noise is scaled by ``late_scale``. The study's own validation curves rise by
    4-8 times their point-to-point noise over training (paper study at 31661be)."""
    ep = VAL_EPISODES[None, :]
    noise = _ar1(rng, seeds, VAL_EPISODES.size, phi=0.5)
    noise[:, 80:] *= late_scale
    level = drift * ep
    if onset is not None:
        level = level + height / (1 + np.exp(-(ep - rng.normal(onset, 10, (seeds, 1))) / scale))
    return level + noise


@pytest.mark.parametrize("null", ["onset_in_mid_window", "sharp_onset_in_mid_window",
                                  "onset_near_800", "sharp_onset_near_800", "linear_drift",
                                  "rising_mean"])
def test_variability_shrinks_null_designs(null):
    """Nulls with the same noise in every window: a learning step of 7x the noise inside the
    mid window (episode 500; gradual, scale 15 episodes, or sharp, scale 8 and 9x the noise:
    the SD around a line read 'reproduced' 42-100% of the time), the same near episode 800
    (the paper's Obstacle-Avoidance onset: 'not reproduced' up to half the time), a linear
    drift, and a rising mean (the old null). Both directions at most 0.07."""
    mid, late = slice(40, 60), slice(80, 100)
    kwargs = {"onset_in_mid_window": dict(onset=500.0),
              "sharp_onset_in_mid_window": dict(onset=500.0, scale=8.0, height=10.0),
              "onset_near_800": dict(onset=800.0),
              "sharp_onset_near_800": dict(onset=800.0, scale=8.0, height=10.0),
              "linear_drift": dict(drift=0.05), "rising_mean": dict(drift=0.02)}[null]

    def draw(rng, alternative):
        r = claim_tests.sd_log_ratios(VAL_EPISODES, _val_curves(rng, **kwargs), mid, late)
        return stats.sign_test(r, alternative).p_value < ALPHA

    assert _rate(lambda r: draw(r, "less")) <= MAX_FPR
    assert _rate(lambda r: draw(r, "greater"), seed=1) <= MAX_FPR


def test_variability_shrinks_power_at_the_stated_effect():
    """Late variability at e5's stated ratio (0.67) of the mid-training one, with an onset in
    the mid window: at the planner's seeds for power 0.9 (from the spread of per-seed log
    ratios in a 400-seed pilot) the sign test reaches power >= 0.8."""
    ratio = CLAIMS["e5_obstacle_variability_shrinks"]["min_effect"]
    mid, late = slice(40, 60), slice(80, 100)
    pilot = claim_tests.sd_log_ratios(
        VAL_EPISODES, _val_curves(np.random.default_rng(5), onset=500.0, late_scale=ratio,
                                  seeds=400), mid, late)
    q = power.shift_probability(np.log(ratio), power.robust_spread(pilot))
    need = power.sign_test_seeds_for_power(q, ALPHA, power=0.9)
    assert need is not None and need > 8  # 8 seeds cannot see a third less noise

    def draw(rng):
        r = claim_tests.sd_log_ratios(
            VAL_EPISODES, _val_curves(rng, onset=500.0, late_scale=ratio, seeds=need), mid, late)
        return stats.sign_test(r, "less").p_value < ALPHA

    assert _rate(draw, seed=6) >= MIN_POWER


def test_sign_test_planner_matches_the_exact_binomial():
    """The planner's seeds: the fewest n whose exact one-sided sign test reaches 0.8 at q."""
    need = power.sign_test_seeds_for_power(0.9, 0.05)
    assert power.sign_test_power(need, 0.9, 0.05) >= 0.8 > power.sign_test_power(need - 1, 0.9,
                                                                                    0.05)
    assert power.sign_test_critical(8, 0.05) == 7  # P(X >= 7 | 8, 1/2) = 9 / 256
    assert power.sign_test_seeds_for_power(0.5, 0.05) is None
