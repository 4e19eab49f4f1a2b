import math

import pytest
import torch

from swarmscale.config import TaskConfig
from swarmscale.env import SwarmEnv
from swarmscale.tasks import (
    ACTION_FORCES,
    SwarmScenario,
    grid_offsets,
    obstacle_collisions,
    task_reward,
)

GTP = TaskConfig(name="go_to_position")
OA = TaskConfig(
    name="obstacle_avoidance", spawn_center=(0.6, -0.6), spawn_std=0.1,
    obstacle_center=(-0.1, 0.1), obstacle_radius=0.2, alpha=2.5, d_thresh=0.3,
)


def test_action_mapping_is_vmas_flat_index():
    # a -> (f(a // 3), f(a % 3)), f = (0, -1, +1): 0 stays, diagonals have norm sqrt(2)
    assert ACTION_FORCES[0].tolist() == [0, 0]
    assert ACTION_FORCES[1].tolist() == [0, -1]
    assert ACTION_FORCES[5].tolist() == [-1, 1]
    assert ACTION_FORCES[8].tolist() == [1, 1]
    assert ACTION_FORCES.shape == (9, 2)


def test_vmas_applies_our_action_mapping():
    env = SwarmEnv(GTP, n_agents=9, num_envs=1)
    env.reset([0])
    before = env.positions().clone()
    env.step(torch.arange(9).view(1, 9))
    delta = env.positions() - before
    # one step from rest: displacement parallel to the force of each action
    for a in range(9):
        f = ACTION_FORCES[a]
        if a == 0:
            assert delta[0, a].abs().max() < 1e-6
        else:
            cos = torch.dot(delta[0, a], f) / (delta[0, a].norm() * f.norm())
            assert cos > 0.999, (a, delta[0, a])


def test_go_to_position_reward_hand_placed():
    pos = torch.tensor([[[-0.8, 0.8], [0.2, 0.8], [0.0, 0.0]]])
    expected = [0.0, -1.0, -math.hypot(0.8, 0.8)]
    assert torch.allclose(task_reward(pos, GTP)[0], torch.tensor(expected), atol=1e-6)


def test_obstacle_reward_hand_placed():
    # agent 0 at 0.1 from the obstacle centre, agent 1 outside d_thresh, agent 2 on the goal
    pos = torch.tensor([[[-0.1, 0.2], [0.5, 0.1], [-0.8, 0.8]]])
    d0 = math.hypot(0.7, 0.6)
    r0 = -d0 - 2.5 * (0.3 - 0.1)
    r1 = -math.hypot(1.3, 0.7)
    expected = torch.tensor([r0, r1, 0.0])
    assert torch.allclose(task_reward(pos, OA)[0], expected, atol=1e-6)


def test_env_reward_equals_formula_after_a_step():
    for task in (GTP, OA):
        env = SwarmEnv(task, n_agents=6, num_envs=3)
        env.reset([1, 2, 3])
        _, rew = env.step(torch.randint(0, 9, (3, 6), generator=torch.Generator().manual_seed(0)))
        assert torch.allclose(rew, task_reward(env.positions(), task), atol=1e-6)


def test_collision_count_hand_made_trajectory():
    # T=3 steps, one env, two agents; obstacle at the origin, R = 0.2
    traj = torch.tensor([
        [[[0.0, 0.1], [1.0, 1.0]]],   # agent 0 inside
        [[[0.2, 0.0], [0.0, -0.15]]],  # agent 0 on the boundary (counts), agent 1 inside
        [[[0.3, 0.0], [0.5, 0.5]]],   # none
    ])
    assert obstacle_collisions(traj, (0.0, 0.0), 0.2).tolist() == [3]
    assert obstacle_collisions(traj, (0.0, 0.0), 0.05).tolist() == [0]


@pytest.mark.parametrize("n", [3, 10, 30])
@pytest.mark.parametrize("b", [1, 8])
def test_observation_shape_and_content(n, b):
    env = SwarmEnv(OA, n_agents=n, num_envs=b)
    obs = env.reset(list(range(b)))
    assert obs.shape == (b, n, 6)
    assert torch.equal(obs[..., :2], env.positions())
    assert torch.all(obs[..., 2:4] == 0)
    assert torch.allclose(obs[..., 4:], torch.tensor([-0.8, 0.8]).expand(b, n, 2))
    obs, rew = env.step(torch.zeros(b, n, dtype=torch.long))
    assert obs.shape == (b, n, 6) and rew.shape == (b, n)


def test_seeded_reset_is_reproducible_and_per_episode():
    a = SwarmEnv(GTP, n_agents=10, num_envs=3)
    b = SwarmEnv(GTP, n_agents=10, num_envs=2)
    pa = a.reset([7, 8, 9])
    pb = b.reset([9, 7])
    # the same seed gives the same start whatever the batch or the slot
    assert torch.equal(pa[2], pb[0]) and torch.equal(pa[0], pb[1])
    assert not torch.equal(pa[0], pa[1])
    again = a.reset([7, 8, 9])
    assert torch.equal(again, pa)


def test_start_grid_geometry():
    off = grid_offsets(10, 0.15)
    assert off.shape == (10, 2)
    # ceil(sqrt(10)) = 4 columns, 3 rows, centred
    assert torch.allclose(off[0], torch.tensor([-1.5 * 0.15, -1.0 * 0.15]))
    assert torch.allclose(off[4], torch.tensor([-1.5 * 0.15, 0.0]))
    env = SwarmEnv(GTP, n_agents=4, num_envs=1)
    pos = env.reset([0])[0, :, :2]
    d = torch.cdist(pos, pos)
    assert d[0, 1].item() == pytest.approx(0.15, abs=1e-6)


def test_scenario_rejects_leftover_kwargs():
    with pytest.raises(TypeError, match="unexpected keyword arguments"):
        SwarmScenario().make_world(1, torch.device("cpu"), task=GTP, n_agents=3, colour="red")


def test_bad_task_config_names_field():
    from swarmscale.config import ConfigError

    with pytest.raises(ConfigError, match="obstacle_center"):
        TaskConfig(name="obstacle_avoidance")
    with pytest.raises(ConfigError, match="unknown task"):
        TaskConfig(name="fly")
