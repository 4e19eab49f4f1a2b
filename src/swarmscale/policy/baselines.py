"""Non-learned reference policies, evaluated on the same episodes as DGQL.

Both share the interface of :class:`swarmscale.policy.execute.DecentralisedPolicy`:
``act(obs, k) -> actions`` with ``obs`` of shape (B, N, 6) =
``[x, y, vx, vy, gx, gy]`` per agent. ``k`` is accepted and ignored: neither
baseline communicates.

* :class:`RandomPolicy`: every agent draws one of the 9 actions uniformly at
  random each step from an explicit :class:`torch.Generator` (seeded from the
  evaluation job's seed, never the global RNG).
* :class:`GreedyPolicy`: every agent pushes towards the goal along the moving
  action whose (normalised) force direction has the largest cosine with its
  goal direction ``g - p``; ties go to the lowest action index. An agent within
  ``stay_radius`` (default: one agent radius, 0.05 m) of the goal takes
  action 0 ("stay") instead, so it does not keep pushing through the goal.
  It ignores velocity, neighbours and the obstacle: an upper bound on
  naive goal-seeking, not an optimal controller.

:data:`BASELINE_POLICIES` maps each name of :data:`swarmscale.config.BASELINES`
to a factory ``(task, seed) -> policy``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import torch
from torch import Tensor

from swarmscale.config import BASELINES, TaskConfig
from swarmscale.sim.tasks import ACTION_FORCES

N_ACTIONS = ACTION_FORCES.shape[0]


class Policy(Protocol):
    """Anything that maps a batch of swarm observations to one action per agent."""

    def act(self, obs: Tensor, k: int) -> Tensor:
        """Actions of every agent.

        Shapes:
            obs: (B, N, 6) -> (B, N) int64 in [0, 9)
        """
        ...


class RandomPolicy:
    """Uniformly random actions from an explicit generator.

    Args:
        generator: The only source of randomness (seed it from the job's seed).
    """

    def __init__(self, generator: torch.Generator):
        self.generator = generator

    def act(self, obs: Tensor, k: int) -> Tensor:
        """One uniform draw over the 9 actions per agent.

        Shapes:
            obs: (B, N, 6) -> (B, N) int64
        """
        b, n = obs.shape[0], obs.shape[1]
        return torch.randint(0, N_ACTIONS, (b, n), generator=self.generator).to(obs.device)


class GreedyPolicy:
    """Head straight for the goal with the best-aligned moving action.

    Args:
        stay_radius: Distance to the goal (metres) within which an agent stays (action 0).
    """

    def __init__(self, stay_radius: float = 0.05):
        if stay_radius < 0:
            raise ValueError(f"stay_radius: must be >= 0, got {stay_radius}")
        self.stay_radius = stay_radius
        dirs = ACTION_FORCES[1:] / torch.linalg.vector_norm(ACTION_FORCES[1:], dim=-1, keepdim=True)
        self.directions = dirs  # (8, 2) unit directions of the moving actions 1..8

    def act(self, obs: Tensor, k: int) -> Tensor:
        """Best-aligned moving action per agent; 0 within ``stay_radius`` of the goal.

        Shapes:
            obs: (B, N, 6) -> (B, N) int64
        """
        to_goal = obs[..., 4:6] - obs[..., 0:2]  # (B, N, 2)
        dist = torch.linalg.vector_norm(to_goal, dim=-1)
        dirs = self.directions.to(device=obs.device, dtype=obs.dtype)
        # cosine up to the positive factor 1/dist: the argmax is the same
        score = to_goal @ dirs.T  # (B, N, 8)
        best = score.argmax(dim=-1) + 1  # first maximum: ties to the lowest index
        return torch.where(dist <= self.stay_radius, torch.zeros_like(best), best)


def _random(task: TaskConfig, seed: int) -> RandomPolicy:
    return RandomPolicy(torch.Generator().manual_seed(int(seed)))


def _greedy(task: TaskConfig, seed: int) -> GreedyPolicy:
    return GreedyPolicy(stay_radius=task.agent_radius)


DETERMINISTIC_BASELINES: tuple[str, ...] = ("greedy",)
"""Baselines whose actions are a function of the observation alone, whatever the seed.

Every seed of such a baseline plays the same episodes, so an evaluation job
plays it once per (task, N, episode) and writes that play under every seed
(:func:`swarmscale.evaluation.evaluate.plan_players`). The random baseline is not
one: its generator is seeded with the job's seed.
"""

BASELINE_POLICIES: dict[str, Callable[[TaskConfig, int], Policy]] = {
    "random": _random,
    "greedy": _greedy,
}
"""Baseline name -> factory ``(task, seed) -> policy`` (keys = :data:`config.BASELINES`)."""

assert tuple(BASELINE_POLICIES) == BASELINES, "BASELINE_POLICIES must cover config.BASELINES"
assert set(DETERMINISTIC_BASELINES) <= set(BASELINES), "DETERMINISTIC_BASELINES must be baselines"


def make_baseline(name: str, task: TaskConfig, seed: int) -> Policy:
    """Build a baseline policy by name.

    Raises:
        ValueError: For a name that is not a baseline.
    """
    if name not in BASELINE_POLICIES:
        raise ValueError(f"variant: {name!r} is not a baseline; expected one of {BASELINES}")
    return BASELINE_POLICIES[name](task, seed)
