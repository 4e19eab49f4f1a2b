"""The packing floor: how close to a goal N discs can possibly get.

Agents are solid discs of radius ``r`` (VMAS spheres), so a swarm of N agents
cannot all sit on the goal: even a perfect policy leaves a mean goal distance
that grows with N. That floor is the reference line of the zero-shot
figures: a terminal distance that rises with N no faster than the floor is
crowding, not a failure of the policy.

:func:`packing_floor` computes it, it does not look it up. The problem
(minimise the mean distance of N non-overlapping disc centres to a point) has
no closed form, so the floor is the best packing found by two steps:

1. **Lattice**: the N points nearest to the goal of a hexagonal lattice of
   spacing ``2 r`` (the densest packing of the plane), minimised over the
   lattice's offset relative to the goal (a grid search over one lattice cell,
   refined by Nelder-Mead).
2. **Relaxation**: that arrangement as the start of a constrained local
   minimisation (SLSQP, ``||p_i - p_j|| >= 2 r`` for every pair), which lets
   the discs near the rim leave the lattice.

The result is the mean goal distance of an arrangement that is checked to be
feasible (no two centres closer than ``2 r``), so it is an upper bound on the
true floor and, for the sizes where the optimum is known (N <= 3, 7), equal to
it. Pure numpy/scipy, cached per ``(N, r)``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.optimize

__all__ = ["packing_floor", "packing_positions", "continuum_floor"]

_SQRT3 = math.sqrt(3.0)


def _lattice_points(offset: np.ndarray, n: int, spacing: float) -> np.ndarray:
    """The n points nearest the origin of a hexagonal lattice shifted by ``offset``.

    Shapes:
        offset: (2,) -> output (n, 2)
    """
    reach = int(math.ceil(math.sqrt(n))) + 3
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1),
                       indexing="ij")
    pts = np.stack([i + 0.5 * j, (_SQRT3 / 2) * j], axis=-1).reshape(-1, 2) * spacing + offset
    d = np.linalg.norm(pts, axis=1)
    return pts[np.argsort(d, kind="stable")[:n]]


def _lattice_cost(offset: np.ndarray, n: int, spacing: float) -> float:
    return float(np.linalg.norm(_lattice_points(offset, n, spacing), axis=1).mean())


def _best_lattice(n: int, spacing: float, grid: int = 24) -> np.ndarray:
    # offsets over one lattice cell (the parallelogram spanned by the two basis vectors)
    a, b = np.meshgrid(np.linspace(0, 1, grid, endpoint=False),
                       np.linspace(0, 1, grid, endpoint=False), indexing="ij")
    cell = np.stack([a + 0.5 * b, (_SQRT3 / 2) * b], axis=-1).reshape(-1, 2) * spacing
    costs = [_lattice_cost(o, n, spacing) for o in cell]
    start = cell[int(np.argmin(costs))]
    res = scipy.optimize.minimize(_lattice_cost, start, args=(n, spacing), method="Nelder-Mead",
                                  options={"xatol": spacing * 1e-4, "fatol": 1e-12})
    best = res.x if res.fun <= min(costs) else start
    return _lattice_points(best, n, spacing)


def _relax(points: np.ndarray, radius: float) -> np.ndarray:
    n = points.shape[0]
    if n < 2:
        return np.zeros_like(points)
    iu, ju = np.triu_indices(n, 1)
    min_sq = (2.0 * radius) ** 2
    scale = 1.0 / radius  # work in units of the radius: a well-conditioned problem

    def cost(x):
        p = x.reshape(n, 2)
        return float(np.sqrt((p * p).sum(1) + 1e-12).mean())

    def cost_grad(x):
        p = x.reshape(n, 2)
        d = np.sqrt((p * p).sum(1) + 1e-12)
        return (p / d[:, None] / n).ravel()

    def cons(x):
        p = x.reshape(n, 2)
        diff = p[iu] - p[ju]
        return (diff * diff).sum(1) - min_sq * scale**2

    def cons_jac(x):
        p = x.reshape(n, 2)
        diff = p[iu] - p[ju]
        jac = np.zeros((iu.size, n, 2))
        rows = np.arange(iu.size)
        jac[rows, iu] = 2 * diff
        jac[rows, ju] = -2 * diff
        return jac.reshape(iu.size, -1)

    x0 = (points * scale).ravel()
    res = scipy.optimize.minimize(
        cost, x0, jac=cost_grad, method="SLSQP",
        constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
        options={"maxiter": 500, "ftol": 1e-12},
    )
    out = res.x.reshape(n, 2) / scale
    return out


def _feasible(points: np.ndarray, radius: float, tol: float = 1e-9) -> bool:
    if points.shape[0] < 2:
        return True
    diff = points[:, None, :] - points[None, :, :]
    d = np.sqrt((diff * diff).sum(-1))
    d[np.diag_indices_from(d)] = np.inf
    return bool(d.min() >= 2 * radius * (1 - tol))


@functools.lru_cache(maxsize=256)
def _floor(n: int, radius: float) -> tuple[float, tuple[tuple[float, float], ...]]:
    if n == 1:
        return 0.0, ((0.0, 0.0),)
    lattice = _best_lattice(n, 2.0 * radius)
    best, best_cost = lattice, float(np.linalg.norm(lattice, axis=1).mean())
    relaxed = _relax(lattice, radius)
    if _feasible(relaxed, radius):
        cost = float(np.linalg.norm(relaxed, axis=1).mean())
        if cost < best_cost:
            best, best_cost = relaxed, cost
    return best_cost, tuple(map(tuple, best.tolist()))


def packing_floor(n_agents: int, radius: float) -> float:
    """Smallest mean distance to a goal point found for N non-overlapping discs (the floor).

    Args:
        n_agents: Number of discs N (>= 1).
        radius: Disc radius r in metres (> 0), the agent radius.

    Returns:
        The mean over discs of the centre's distance to the goal, in metres,
        of a feasible arrangement (an upper bound on the true minimum; exact
        for N <= 3 and N = 7).

    Raises:
        ValueError: On N < 1 or r <= 0.
    """
    n, r = _check(n_agents, radius)
    return _floor(n, r)[0]


def packing_positions(n_agents: int, radius: float) -> np.ndarray:
    """The arrangement behind :func:`packing_floor`, goal at the origin.

    Shapes:
        output: (n_agents, 2) disc centres in metres
    """
    n, r = _check(n_agents, radius)
    return np.array(_floor(n, r)[1], dtype=float)


def continuum_floor(n_agents: int, radius: float) -> float:
    """The floor of a continuum of discs at hexagonal density: ``(2/3) sqrt(N A / pi)``.

    ``A = 2 sqrt(3) r^2`` is the area one disc takes in the densest packing;
    N of them fill a disc of radius ``R = sqrt(N A / pi)`` around the goal,
    whose mean distance to the centre is ``2 R / 3``. A quick approximation of
    :func:`packing_floor` (within a few per cent from N = 10 on), not a bound.
    """
    n, r = _check(n_agents, radius)
    return (2.0 / 3.0) * math.sqrt(n * 2.0 * _SQRT3 * r * r / math.pi)


def _check(n_agents: int, radius: float) -> tuple[int, float]:
    n = int(n_agents)
    if n < 1:
        raise ValueError(f"n_agents: need at least 1 disc, got {n_agents}")
    r = float(radius)
    if not r > 0:
        raise ValueError(f"radius: must be > 0, got {radius}")
    return n, r
