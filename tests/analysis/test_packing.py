"""The packing floor: exact values where the optimum is known, feasibility, scaling."""

import math

import numpy as np
import pytest

from swarmscale.analysis.packing import continuum_floor, packing_floor, packing_positions

R = 0.05


@pytest.mark.parametrize("n, expected", [
    (1, 0.0),                      # one disc sits on the goal
    (2, R),                        # two touching discs, the goal at the contact point
    (3, 2 * R / math.sqrt(3)),     # equilateral triangle of side 2r around the goal
    (4, (2 + 2 * math.sqrt(3)) * R / 4),  # rhombus of two triangles beats the square (sqrt 2 r)
    (7, 12 * R / 7),               # hexagon: one disc on the goal, six at 2r
])
def test_known_optima(n, expected):
    assert packing_floor(n, R) == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("n", [2, 5, 10, 15, 23, 30])
def test_arrangement_is_feasible_and_gives_the_floor(n):
    pos = packing_positions(n, R)
    assert pos.shape == (n, 2)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)[np.triu_indices(n, 1)]
    assert d.min() >= 2 * R * (1 - 1e-9)  # no two discs overlap
    assert np.linalg.norm(pos, axis=1).mean() == pytest.approx(packing_floor(n, R))


def test_floor_grows_with_n_and_scales_with_radius():
    floors = [packing_floor(n, R) for n in range(1, 31)]
    assert all(b >= a for a, b in zip(floors, floors[1:], strict=False))
    assert packing_floor(15, 2 * R) == pytest.approx(2 * packing_floor(15, R), rel=1e-6)
    # the crowding the zero-shot claims must control for: +41 % from N = 15 to 30
    assert packing_floor(30, R) / packing_floor(15, R) == pytest.approx(1.41, abs=0.01)


def test_continuum_approximation_is_close_for_larger_swarms():
    for n in (10, 15, 20, 30):
        assert packing_floor(n, R) == pytest.approx(continuum_floor(n, R), rel=0.02)


@pytest.mark.parametrize("n, r, needle", [(0, R, "n_agents"), (3, 0.0, "radius"),
                                          (3, -1.0, "radius")])
def test_bad_input_is_named(n, r, needle):
    with pytest.raises(ValueError, match=needle):
        packing_floor(n, r)
