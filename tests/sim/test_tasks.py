import math

import pytest
import torch

from swarmscale.config import TaskConfig
from swarmscale.sim.env import SwarmEnv
from swarmscale.sim.tasks import (
    ACTION_FORCES,
    SwarmScenario,
    grid_offsets,
    observe,
    obstacle_collisions,
    start_centre,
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


def test_surface_distance_reward_hand_placed():
    """The authors' penalty: 2.5 max(0, 1 - s_i), s_i the surface distance, R = 0.05."""
    task = TaskConfig(name="obstacle_avoidance", obstacle_center=(-0.1, 0.1),
                      obstacle_radius=0.05, agent_radius=0.05, alpha=2.5, d_thresh=1.0,
                      penalty_from="surface")
    pos = torch.tensor([[[0.4, 0.1], [1.5, 0.1]]])
    # agent 0: centre distance 0.5, surface 0.5 - 0.05 - 0.05 = 0.4 -> penalty 2.5 * 0.6
    r0 = -math.hypot(1.2, 0.7) - 1.5
    # agent 1: surface distance 1.5 > 1.0: no penalty
    r1 = -math.hypot(2.3, 0.7)
    assert torch.allclose(task_reward(pos, task)[0], torch.tensor([r0, r1]), atol=1e-6)
    centre = TaskConfig(**{**task.__dict__, "penalty_from": "centre"})
    assert task_reward(pos, centre)[0, 0].item() == pytest.approx(-math.hypot(1.2, 0.7) - 1.25)


def test_goal_frame_and_index_feature():
    pos = torch.tensor([[[0.2, 0.8], [-0.8, 0.0]]])
    vel = torch.tensor([[[0.1, 0.0], [0.0, -0.1]]])
    world = observe(pos, vel, GTP)
    assert world[0, 0].tolist() == pytest.approx([0.2, 0.8, 0.1, 0.0, -0.8, 0.8])
    goal = observe(pos, vel, TaskConfig(name="go_to_position", obs_frame="goal"))
    assert goal[0, 0].tolist() == pytest.approx([1.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    assert goal[0, 1].tolist() == pytest.approx([0.0, -0.8, 0.0, -0.1, 0.0, 0.0])
    indexed = TaskConfig(name="go_to_position", index_feature=True)
    obs = observe(pos, vel, indexed)
    assert indexed.n_obs == 7 and obs.shape == (1, 2, 7)
    assert obs[0, :, 6].tolist() == [0.0, 1.0] and torch.equal(obs[..., :6], world)


def test_env_observes_in_the_task_frame():
    task = TaskConfig(name="go_to_position", obs_frame="goal", index_feature=True)
    env = SwarmEnv(task, 3, num_envs=2)
    obs = env.reset([5, 6])
    goal = torch.tensor(task.goal)
    assert obs.shape == (2, 3, 7)
    assert torch.allclose(obs[..., :2], env.positions() - goal)
    assert obs[..., 6].tolist() == [[0.0, 1.0, 2.0]] * 2
    obs, _ = env.step(torch.zeros(2, 3, dtype=torch.long))
    assert torch.allclose(obs[..., :2], env.positions() - goal)


def test_training_and_evaluation_forms_of_a_task():
    task = TaskConfig(name="obstacle_avoidance", obstacle_center=(-0.1, 0.1), spawn_std=0.1,
                      train_spawn_std=0.0, eval_max_steps=50)
    assert task.for_training().spawn_std == 0.0 and task.for_training().max_steps == 100
    assert task.for_evaluation().max_steps == 50 and task.for_evaluation().spawn_std == 0.1
    # a fixed training start: every seed gives the same centre
    fixed = task.for_training()
    assert start_centre(fixed, 1).tolist() == start_centre(fixed, 2).tolist()
    assert start_centre(fixed, 1).tolist() == pytest.approx(list(fixed.spawn_center))
    assert start_centre(task, 1).tolist() != start_centre(task, 2).tolist()
    assert TaskConfig(name="go_to_position").for_training() == TaskConfig(name="go_to_position")


@pytest.mark.parametrize("key, value", [("reward", "team"), ("penalty_from", "edge"),
                                        ("train_spawn_std", -0.1), ("eval_max_steps", 0),
                                        ("obs_frame", "agent")])
def test_bad_protocol_keys_are_named(key, value):
    with pytest.raises(ValueError, match=key):
        TaskConfig(name="go_to_position", **{key: value})


# --- the authors' start-grid arithmetic (env.grid_offsets: float64) and given centres


def _authors_grid(centre, n, spacing=0.15):
    """Their arithmetic, written out: a float32 centre plus offsets computed as Python floats
    (double precision), one agent and coordinate at a time, as 0-d tensors."""
    cx, cy = torch.tensor(centre, dtype=torch.float32)
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    out = []
    for i in range(rows):
        for j in range(cols):
            if len(out) < n:
                out.append([cx + (j - (cols - 1) / 2) * spacing,
                            cy + (i - (rows - 1) / 2) * spacing])
    return torch.tensor(out)


@pytest.mark.parametrize("n", [5, 9, 10, 11, 12, 16, 20, 26, 30])
def test_float64_grid_is_the_authors_arithmetic_bit_for_bit(n):
    centre = (1.09122467, -1.16718519)  # the authors' first Go-to-Position test start
    c = torch.tensor(centre, dtype=torch.float32)
    ours = c + grid_offsets(n, 0.15, "float64")
    assert ours.dtype == torch.float32
    assert torch.equal(ours, _authors_grid(centre, n))
    # the offsets themselves: at 4 columns (N = 10..16) float32(1.5) * float32(0.15) is one
    # float32 step away from float32(1.5 * 0.15), in the outer columns only
    diff = grid_offsets(n, 0.15, "float64") != grid_offsets(n, 0.15, "float32")
    outer = (torch.arange(n) % 4 == 0) | (torch.arange(n) % 4 == 3)
    if n in (10, 11, 12):  # 3 rows: the row offsets are +-0.15 and 0, exact either way
        assert torch.equal(diff[:, 0], outer) and not diff[:, 1].any()


def test_the_two_grid_arithmetics_part_on_some_of_the_authors_starts():
    """Whether the offset's last bit survives the addition depends on the centre."""
    from swarmscale.starts import authors_test_starts

    gaps = []
    for centres in authors_test_starts().values():
        for centre in centres:
            c = torch.tensor(centre, dtype=torch.float32)
            ours = c + grid_offsets(12, 0.15, "float64")
            assert torch.equal(ours, _authors_grid(centre, 12))
            gaps.append((ours - (c + grid_offsets(12, 0.15, "float32"))).abs().max().item())
    assert 0 < max(gaps) < 1.2e-7 and min(gaps) == 0


def test_float32_grid_is_the_unchanged_suite_grid():
    n = 12
    col = (torch.arange(n) % 4).float() - 1.5
    row = (torch.arange(n) // 4).float() - 1.0
    assert torch.equal(grid_offsets(n, 0.15), torch.stack([col, row], -1) * 0.15)
    with pytest.raises(ValueError, match="precision must be float32 or float64"):
        grid_offsets(4, 0.15, "float16")


def test_env_lays_the_grid_around_given_centres_in_the_tasks_precision():
    import dataclasses

    task = dataclasses.replace(GTP, grid_offsets="float64")
    centres = torch.tensor([[1.09122467, -1.16718519], [0.273297071, -0.557283998]])
    env = SwarmEnv(task, n_agents=12, num_envs=2)
    obs = env.reset(centres=centres)
    for b in range(2):
        assert torch.equal(obs[b, :, :2], _authors_grid(centres[b].tolist(), 12))
    with pytest.raises(ValueError, match="give episode_seeds or centres"):
        env.reset([1, 2], centres=centres)
    with pytest.raises(ValueError, match=r"centres: expected shape \(2, 2\)"):
        env.reset(centres=torch.zeros(2, 3))
    seeded = env.reset([5, 6])  # seeds again: the given centres are forgotten
    assert torch.equal(seeded, SwarmEnv(task, n_agents=12, num_envs=2).reset([5, 6]))
