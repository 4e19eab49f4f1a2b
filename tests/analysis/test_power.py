"""Power planning: exact binomial power of sign tests, by hand."""

import numpy as np
import pytest
import scipy.stats

from swarmscale.analysis import power


def test_sign_test_critical_and_power_by_hand():
    assert power.sign_test_critical(8, 0.05) == 7  # P(X >= 7) = 9/256 = 0.035
    assert power.sign_test_critical(8, 0.01) == 8  # P(X = 8) = 1/256
    assert power.sign_test_critical(4, 0.05) is None  # 1/16 > 0.05
    want = scipy.stats.binom.sf(6, 8, 0.9)  # P(X >= 7 | q = 0.9)
    assert power.sign_test_power(8, 0.9, 0.05) == pytest.approx(want)
    assert power.sign_test_power(4, 0.99, 0.05) == 0.0


def test_seeds_for_power_is_the_fewest_reaching_it():
    need = power.sign_test_seeds_for_power(0.8, 0.05)
    assert power.sign_test_power(need, 0.8, 0.05) >= 0.8
    assert all(power.sign_test_power(n, 0.8, 0.05) < 0.8 for n in range(1, need))
    assert power.sign_test_seeds_for_power(0.5, 0.05) is None
    with pytest.raises(ValueError, match="alpha"):
        power.sign_test_seeds_for_power(0.9, 1.5)


def test_shift_probability_and_spread():
    assert power.shift_probability(0.3, 0.3) == pytest.approx(scipy.stats.norm.cdf(1.0))
    assert power.shift_probability(-0.3, 0.3) == pytest.approx(scipy.stats.norm.cdf(1.0))
    assert power.shift_probability(0.1, 0.0) == 1.0
    x = np.array([1.0, 2.0, 3.0, 4.0, 100.0, np.inf])
    assert power.robust_spread(x) == pytest.approx(1.482602218505602 * 1.0)
    assert power.robust_spread(np.array([5.0, 5.0, 5.0, 6.0])) == pytest.approx(0.5)  # SD


def test_equivalence_sign_seeds():
    need = power.equivalence_sign_seeds(75.0, 75.0, 50.0, 0.05)
    q = power.shift_probability(75.0, 50.0)
    assert 2 * power.sign_test_power(need, q, 0.05) - 1 >= 0.8
    assert power.equivalence_sign_seeds(0.0, 75.0, 50.0, 0.05) is None
