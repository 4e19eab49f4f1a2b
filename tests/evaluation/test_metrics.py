"""Hand-computed metric values on tiny hand-made trajectories."""

import math

import pytest
import torch

from swarmscale.config import EvalConfig, TaskConfig
from swarmscale.evaluation.metrics import METRIC_COLUMNS, episode_metrics, first_true

GOAL = (0.0, 0.0)
EV = EvalConfig(n_agents=(2,), episodes=1, goal_radius=0.1, distance_threshold=0.5)


def gtp() -> TaskConfig:
    return TaskConfig(name="go_to_position", goal=GOAL, agent_radius=0.05, contact_margin=0.01)


def oa() -> TaskConfig:
    return TaskConfig(
        name="obstacle_avoidance", goal=GOAL, obstacle_center=(1.0, 0.0), obstacle_radius=0.2,
        agent_radius=0.05, contact_margin=0.01,
    )


def traj() -> torch.Tensor:
    """Two agents, T = 2, one episode: positions (3, 1, 2, 2).

    agent 0: (1, 0) -> (0.8, 0) -> (0.75, 0)   (moves 0.2 then 0.05)
    agent 1: (0, 1) -> (0, 0.5) -> (0, 0.05)   (moves 0.5 then 0.45)
    """
    return torch.tensor([
        [[[1.0, 0.0], [0.0, 1.0]]],
        [[[0.8, 0.0], [0.0, 0.5]]],
        [[[0.75, 0.0], [0.0, 0.05]]],
    ])


def test_go_to_position_values():
    pos = traj()
    rew = torch.tensor([[[-1.0, -2.0]], [[-0.5, -0.25]]])  # (2, 1, 2)
    m = episode_metrics(pos, rew, gtp(), EV)
    assert tuple(m) == METRIC_COLUMNS
    assert m["terminal_distance"].item() == pytest.approx((0.75 + 0.05) / 2)
    assert m["initial_distance"].item() == pytest.approx(1.0)
    assert m["return"].item() == pytest.approx(-3.75)
    assert math.isnan(m["obstacle_collisions"].item())
    assert math.isnan(m["obstacle_contacts"].item())
    assert math.isnan(m["mean_min_obstacle_distance"].item())
    assert m["frac_in_goal"].item() == pytest.approx(0.5)  # agent 1 at 0.05 <= 0.1
    # mean goal distance: t0 1.0, t1 0.65, t2 0.4 -> first below 0.5 at t = 2
    assert m["time_to_threshold"].item() == 2.0
    assert m["path_length"].item() == pytest.approx(((0.2 + 0.05) + (0.5 + 0.45)) / 2)
    # separations at t = 1, 2: sqrt(0.8^2 + 0.5^2), sqrt(0.75^2 + 0.05^2)
    assert m["min_separation"].item() == pytest.approx(math.hypot(0.75, 0.05))
    assert m["agent_contacts"].item() == 0
    assert m["agent_contacts"].dtype == torch.int64
    # centroid (0.375, 0.025): both agents at the same distance
    assert m["dispersion"].item() == pytest.approx(math.hypot(0.375, 0.025))


def test_obstacle_counts_and_distances():
    pos = traj()
    rew = torch.zeros(2, 1, 2)
    m = episode_metrics(pos, rew, oa(), EV)
    # agent 0 to obstacle (1, 0): t1 0.2, t2 0.25 (t0 = 0.0 is the start: not counted)
    assert m["obstacle_collisions"].item() == 1.0  # 0.2 <= R = 0.2
    assert m["obstacle_contacts"].item() == 2.0  # 0.25 <= 0.2 + 0.05 + 0.01
    # agent 1: t1 hypot(1, 0.5), t2 hypot(1, 0.05) -> min hypot(1, 0.05)
    assert m["mean_min_obstacle_distance"].item() == pytest.approx(
        (0.2 + math.hypot(1.0, 0.05)) / 2
    )


def test_agent_contacts_counts_pairs_and_steps():
    # three agents, T = 2; pairs (0,1) touch at t = 1 and 2, (1,2) at t = 2 only
    pos = torch.tensor([
        [[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]],
        [[[0.0, 0.0], [0.11, 0.0], [2.0, 0.0]]],
        [[[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]]],
    ])
    m = episode_metrics(pos, torch.zeros(2, 1, 3), gtp(), EV)
    assert m["agent_contacts"].item() == 3  # touch radius 2 * 0.05 + 0.01 = 0.11
    assert m["min_separation"].item() == pytest.approx(0.1)


def test_vectorised_over_episodes_and_never_reached():
    pos = traj().repeat(1, 3, 1, 1)
    pos[:, 1] += 10.0  # episode 1 far away: never below the threshold
    m = episode_metrics(pos, torch.zeros(2, 3, 2), gtp(), EV)
    assert m["terminal_distance"].shape == (3,)
    assert math.isnan(m["time_to_threshold"][1].item())
    assert m["time_to_threshold"][0].item() == m["time_to_threshold"][2].item() == 2.0
    assert m["terminal_distance"][0] == m["terminal_distance"][2]


def test_first_true():
    mask = torch.tensor([[False, True, False], [True, True, False]])
    out = first_true(mask)
    assert out[0] == 1 and out[1] == 0 and math.isnan(out[2])


def test_bad_shapes():
    with pytest.raises(ValueError, match="rewards"):
        episode_metrics(traj(), torch.zeros(3, 1, 2), gtp(), EV)
    with pytest.raises(ValueError, match="positions"):
        episode_metrics(traj()[..., 0], torch.zeros(2, 1, 2), gtp(), EV)


def test_authors_hit_count_and_first_step_distance():
    pos = traj()
    m = episode_metrics(pos, torch.zeros(2, 1, 2), oa(), EV)
    # agent 0 to the obstacle at (1, 0): t1 0.2, t2 0.25 -> both <= 0.3; agent 1 never
    assert EV.hit_radius == 0.3
    assert m["obstacle_hits"].item() == 2.0
    wide = EvalConfig(n_agents=(2,), episodes=1, hit_radius=0.21)
    assert episode_metrics(pos, torch.zeros(2, 1, 2), oa(), wide)["obstacle_hits"].item() == 1.0
    # after the first step: agent 0 at 0.8, agent 1 at 0.5 from the goal
    assert m["first_step_distance"].item() == pytest.approx((0.8 + 0.5) / 2)
    assert math.isnan(episode_metrics(pos, torch.zeros(2, 1, 2), gtp(), EV)[
        "obstacle_hits"].item())
