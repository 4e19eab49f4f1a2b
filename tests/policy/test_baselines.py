"""Baselines: greedy picks the expected action; random is seeded."""

import torch

from swarmscale.config import BASELINES, TaskConfig
from swarmscale.policy.baselines import BASELINE_POLICIES, GreedyPolicy, RandomPolicy, make_baseline
from swarmscale.sim.tasks import ACTION_FORCES


def obs_at(points, goal=(0.0, 0.0)):
    """Observations of agents at `points` (no velocity), shape (1, N, 6)."""
    rows = [[x, y, 0.0, 0.0, goal[0], goal[1]] for x, y in points]
    return torch.tensor([rows])


def test_registry_covers_config_baselines():
    assert set(BASELINE_POLICIES) == set(BASELINES)
    task = TaskConfig(name="go_to_position")
    for name in BASELINES:
        act = make_baseline(name, task, 0).act(obs_at([(1.0, 0.0), (0.0, 1.0)]), 5)
        assert act.shape == (1, 2) and act.dtype == torch.int64


def test_greedy_hand_placed_agents():
    # goal at the origin; expected force direction = sign of (g - p)
    points = [
        (1.0, 0.0),    # go -x        -> force (-1, 0)
        (-1.0, 0.0),   # go +x        -> force (+1, 0)
        (0.0, 1.0),    # go -y        -> force (0, -1)
        (0.0, -1.0),   # go +y        -> force (0, +1)
        (1.0, 1.0),    # go (-1, -1)  -> diagonal
        (-1.0, 0.9),   # go (1, -0.9) -> diagonal (+1, -1)
        (-1.0, 0.3),   # go (1, -0.3) -> straight +x (angle 16.7 deg < 22.5)
        (0.01, 0.0),   # within the stay radius -> 0
    ]
    act = GreedyPolicy(stay_radius=0.05).act(obs_at(points), 5)[0]
    expected_forces = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (1, 0), (0, 0)]
    for a, f in zip(act.tolist(), expected_forces, strict=True):
        assert tuple(ACTION_FORCES[a].tolist()) == f
    assert act[-1] == 0


def test_greedy_ties_to_lowest_index():
    policy = GreedyPolicy(stay_radius=0.0)
    # make actions 6 (+x) and 8 (+x, +y) score the same for a goal straight ahead in +x
    policy.directions = policy.directions.clone()
    policy.directions[7] = policy.directions[5]
    act = policy.act(obs_at([(-1.0, 0.0)]), 5)
    assert act.tolist() == [[6]]
    # on the goal with stay radius 0: dist 0 <= 0 -> stay
    assert policy.act(obs_at([(0.0, 0.0)]), 5).tolist() == [[0]]


def test_random_is_seeded_and_uniform():
    obs = torch.zeros(64, 30, 6)
    a1 = RandomPolicy(torch.Generator().manual_seed(3)).act(obs, 5)
    a2 = RandomPolicy(torch.Generator().manual_seed(3)).act(obs, 5)
    a3 = RandomPolicy(torch.Generator().manual_seed(4)).act(obs, 5)
    assert torch.equal(a1, a2) and not torch.equal(a1, a3)
    counts = torch.bincount(a1.flatten(), minlength=9).float()
    assert a1.min() >= 0 and a1.max() <= 8
    assert (counts / counts.sum() - 1 / 9).abs().max() < 0.03
    # the global RNG is untouched
    torch.manual_seed(0)
    before = torch.rand(1)
    torch.manual_seed(0)
    RandomPolicy(torch.Generator().manual_seed(3)).act(obs, 5)
    assert torch.equal(torch.rand(1), before)


def test_deterministic_baselines_act_the_same_for_every_seed():
    """greedy's actions do not depend on the seed (a job plays it once); random's do."""
    from swarmscale.policy.baselines import DETERMINISTIC_BASELINES

    assert DETERMINISTIC_BASELINES == ("greedy",) and set(DETERMINISTIC_BASELINES) <= set(BASELINES)
    task = TaskConfig(name="go_to_position")
    obs = torch.randn(4, 12, 6, generator=torch.Generator().manual_seed(0))
    for name in BASELINES:
        a, b = (make_baseline(name, task, s).act(obs, 5) for s in (0, 7))
        assert torch.equal(a, b) == (name in DETERMINISTIC_BASELINES), name
