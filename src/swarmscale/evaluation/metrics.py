"""Per-episode evaluation metrics from trajectory tensors (Section 5.2 and extras).

Pure functions of the recorded trajectory, vectorised over the episodes of a
batch, computed in float64. Conventions (also in ``docs/METRICS.md``):

* ``positions`` holds ``T + 1`` states: index 0 is the start state, index
  ``t >= 1`` the state after step ``t``. ``rewards[t - 1]`` is the reward of
  step ``t``.
* Counts and minima over time (collisions, contacts, separations, obstacle
  distances) use the states after a step, ``t = 1..T``: the start state is the
  scenario's choice, not the policy's.
* ``time_to_threshold`` searches ``t = 0..T`` and is NaN when the mean goal
  distance never drops below the threshold.
* Obstacle metrics are NaN for a task without obstacle.

The column names returned by :func:`episode_metrics` are the metric columns of
:data:`swarmscale.tables.EVAL_SCHEMA`.
"""

from __future__ import annotations

import torch
from torch import Tensor

from swarmscale.config import EvalConfig, TaskConfig

METRIC_COLUMNS = (
    "terminal_distance",
    "initial_distance",
    "return",
    "obstacle_collisions",
    "obstacle_contacts",
    "frac_in_goal",
    "time_to_threshold",
    "path_length",
    "agent_contacts",
    "min_separation",
    "mean_min_obstacle_distance",
    "dispersion",
    "obstacle_hits",
    "first_step_distance",
)
"""Metric columns of an evaluation row, in schema order."""


def pairwise_distances(pos: Tensor) -> Tensor:
    """Centre distances between all agent pairs.

    Shapes:
        pos: (..., N, 2) -> (..., N, N)
    """
    diff = pos.unsqueeze(-2) - pos.unsqueeze(-3)
    return torch.linalg.vector_norm(diff, dim=-1)


def first_true(mask: Tensor) -> Tensor:
    """Index of the first True along dim 0, as float; NaN where there is none.

    Shapes:
        mask: (T, ...) bool -> (...) float64
    """
    steps = torch.arange(mask.shape[0], dtype=torch.float64).view(-1, *([1] * (mask.dim() - 1)))
    big = torch.full_like(steps, float("inf")).expand(mask.shape)
    first = torch.where(mask, steps.expand(mask.shape), big).amin(dim=0)
    return torch.where(torch.isinf(first), torch.full_like(first, float("nan")), first)


def episode_metrics(
    positions: Tensor, rewards: Tensor, task: TaskConfig, evaluation: EvalConfig
) -> dict[str, Tensor]:
    """All per-episode metrics of a batch of episodes.

    Args:
        positions: Agent centres, start state included.
        rewards: Per-agent rewards of steps 1..T.
        task: The task (goal, obstacle, radii).
        evaluation: The evaluation protocol (goal radius, distance threshold).

    Shapes:
        positions: (T + 1, B, N, 2); rewards: (T, B, N) -> dict of (B,) tensors
        (``agent_contacts`` int64, every other metric float64)

    Raises:
        ValueError: On inconsistent shapes or fewer than 2 agents.
    """
    if positions.dim() != 4 or positions.shape[-1] != 2:
        raise ValueError(f"positions: expected (T + 1, B, N, 2), got {tuple(positions.shape)}")
    steps, batch, n = positions.shape[0] - 1, positions.shape[1], positions.shape[2]
    if steps < 1:
        raise ValueError("positions: need at least one step after the start state")
    if tuple(rewards.shape) != (steps, batch, n):
        raise ValueError(
            f"rewards: expected {(steps, batch, n)} to match positions, got {tuple(rewards.shape)}"
        )
    if n < 2:
        raise ValueError(f"positions: a swarm needs at least 2 agents, got {n}")
    pos = positions.to(torch.float64)
    after = pos[1:]  # (T, B, N, 2): states after each step
    goal = torch.tensor(task.goal, dtype=torch.float64)
    d_goal = torch.linalg.vector_norm(pos - goal, dim=-1)  # (T+1, B, N)
    nan = torch.full((batch,), float("nan"), dtype=torch.float64)

    out: dict[str, Tensor] = {}
    out["terminal_distance"] = d_goal[-1].mean(dim=-1)
    out["initial_distance"] = d_goal[0].mean(dim=-1)
    out["return"] = rewards.to(torch.float64).sum(dim=(0, 2))

    if task.has_obstacle:
        center = torch.tensor(task.obstacle_center, dtype=torch.float64)
        d_obs = torch.linalg.vector_norm(after - center, dim=-1)  # (T, B, N)
        contact_r = task.obstacle_radius + task.agent_radius + task.contact_margin
        out["obstacle_collisions"] = (d_obs <= task.obstacle_radius).sum(dim=(0, 2)).double()
        out["obstacle_contacts"] = (d_obs <= contact_r).sum(dim=(0, 2)).double()
    else:
        out["obstacle_collisions"] = nan.clone()
        out["obstacle_contacts"] = nan.clone()

    out["frac_in_goal"] = (d_goal[-1] <= evaluation.goal_radius).double().mean(dim=-1)
    out["time_to_threshold"] = first_true(d_goal.mean(dim=-1) < evaluation.distance_threshold)
    steps_len = torch.linalg.vector_norm(pos[1:] - pos[:-1], dim=-1)  # (T, B, N)
    out["path_length"] = steps_len.sum(dim=0).mean(dim=-1)

    dist = pairwise_distances(after)  # (T, B, N, N)
    upper = torch.triu(torch.ones(n, n, dtype=torch.bool), diagonal=1)
    pair_d = dist[..., upper]  # (T, B, P)
    touch = 2 * task.agent_radius + task.contact_margin
    out["agent_contacts"] = (pair_d <= touch).sum(dim=(0, 2)).to(torch.int64)
    out["min_separation"] = pair_d.amin(dim=(0, 2))

    if task.has_obstacle:
        out["mean_min_obstacle_distance"] = d_obs.amin(dim=0).mean(dim=-1)
    else:
        out["mean_min_obstacle_distance"] = nan.clone()

    final = pos[-1]  # (B, N, 2)
    centroid = final.mean(dim=1, keepdim=True)
    out["dispersion"] = torch.linalg.vector_norm(final - centroid, dim=-1).mean(dim=-1)

    if task.has_obstacle:  # the authors' hit count: centre distance <= hit_radius after a step
        out["obstacle_hits"] = (d_obs <= evaluation.hit_radius).sum(dim=(0, 2)).double()
    else:
        out["obstacle_hits"] = nan.clone()
    out["first_step_distance"] = d_goal[1].mean(dim=-1)  # the authors' "beginning" distance
    assert tuple(out) == METRIC_COLUMNS
    return out
