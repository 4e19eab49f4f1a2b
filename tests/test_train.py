"""DGQL training: TD target, target sync, epsilon, determinism, errors, checkpoints."""

import dataclasses
import math

import pandas as pd
import pytest
import torch

from swarmscale import train as train_mod
from swarmscale.checkpoint import CheckpointError, load_policy, save_policy
from swarmscale.config import ModelConfig, RunConfig, TaskConfig, TrainConfig
from swarmscale.model import GraphQNetwork
from swarmscale.train import (
    CURVE_COLUMNS,
    Trainer,
    td_loss,
    td_target,
    train,
    train_episode_seed,
)


def tiny_run(task="go_to_position", variant="dgql", seed=0, reward="individual", **train_over):
    task_cfg = TaskConfig(name=task, max_steps=8, reward=reward,
                          obstacle_center=(-0.1, 0.1) if task != "go_to_position" else None)
    over = dict(episodes=4, n_agents=4, num_envs=2, validate_every=2, validation_episodes=2,
                target_update=5, compile=False)  # eager here; tests/test_optim.py compiles
    over.update(train_over)
    return RunConfig(task_cfg, ModelConfig(hidden=8, head_hidden=8), TrainConfig(**over),
                     variant, seed)


def test_td_target_and_loss_by_hand():
    # two transitions, two agents; gamma = 0.5
    rewards = torch.tensor([[1.0, -1.0], [0.0, 2.0]])
    next_q = torch.zeros(2, 2, 9)
    next_q[0, 0, 3], next_q[0, 1, 0], next_q[1, 0, 8], next_q[1, 1, 1] = 4.0, 2.0, -1.0, 6.0
    next_q[1, 0] -= 1.0  # all of agent 0's Q in transition 1 are <= -1: max is -1
    next_q[1, 0, 8] = -1.0
    y = td_target(rewards, next_q, gamma=0.5)
    assert torch.allclose(y, torch.tensor([[3.0, 0.0], [-0.5, 5.0]]))
    q = torch.zeros(2, 2, 9)
    q[0, 0, 1], q[0, 1, 2], q[1, 0, 0], q[1, 1, 5] = 1.0, 2.0, 0.5, 4.0
    actions = torch.tensor([[1, 2], [0, 5]])
    # errors: 1-3 = -2, 2-0 = 2, 0.5+0.5 = 1, 4-5 = -1 -> mean of 4, 4, 1, 1 = 2.5
    assert td_loss(q, actions, y).item() == pytest.approx(2.5)


def test_target_network_syncs_exactly_every_period():
    trainer = Trainer(tiny_run(target_update=5))
    trainer.collect(4, [0, 1], validate=False)  # 16 transitions: no learning yet
    trainer.collect(4, [2, 3], validate=False)  # 32 at the last step: 2 gradient steps
    snapshot = lambda: torch.cat([p.detach().clone().reshape(-1)  # noqa: E731
                                  for p in trainer.target.parameters()])
    changes = []
    before = snapshot()
    for _ in range(23):
        trainer.learn(1)
        now = snapshot()
        changes.append(not torch.equal(now, before))
        before = now
        if changes[-1]:
            online = torch.cat([p.detach().reshape(-1) for p in trainer.online.parameters()])
            assert torch.equal(now, online)
    steps = [trainer.grad_steps - 23 + i + 1 for i, c in enumerate(changes) if c]
    assert steps and all(s % 5 == 0 for s in steps)
    assert len(steps) == sum(1 for s in range(trainer.grad_steps - 22, trainer.grad_steps + 1)
                             if s % 5 == 0)


def test_learn_with_several_updates_per_step_counts_gradient_steps():
    trainer = Trainer(tiny_run(updates_per_step=2))
    trainer.collect(4, [0, 1], validate=False)
    assert trainer.env_steps == 16 and trainer.grad_steps == 0  # < learning_starts = 32
    trainer.collect(4, [2, 3], validate=False)
    # the 32nd transition arrives with the last step: 2 envs x 2 updates
    assert trainer.env_steps == 32 and trainer.grad_steps == 4


def test_epsilon_endpoints():
    paper = TrainConfig()
    assert paper.epsilon(0) == 1.0
    assert paper.epsilon(300) == pytest.approx(math.exp(-0.3))
    assert paper.epsilon(10_000) == 0.01
    old = TrainConfig(eps_start=0.99, eps_min=0.05, eps_decay=0.01, exploration="joint")
    assert old.epsilon(0) == 0.99 and old.epsilon(1000) == 0.05


def test_exploration_modes():
    trainer = Trainer(tiny_run(exploration="joint"))
    greedy = torch.zeros(200, 6, dtype=torch.int64)
    acts = trainer._explore(greedy, torch.full((200,), 0.5))
    explored = (acts != 0).any(dim=1)
    # joint: an explored swarm draws all agents at random (some may pick 0 by chance)
    assert 0.3 < explored.float().mean() < 0.7
    trainer = Trainer(tiny_run())
    acts = trainer._explore(greedy, torch.tensor([0.0] * 100 + [1.0] * 100))
    assert (acts[:100] == 0).all() and (acts[100:] != 0).float().mean() > 0.8


def test_episode_seeds_disjoint_from_validation_and_evaluation():
    seeds = {train_episode_seed(s, e) for s in range(8) for e in range(1000)}
    assert len(seeds) == 8000
    assert not seeds & set(range(900_000, 1_100_000))
    with pytest.raises(ValueError):
        train_episode_seed(0, 100_000)


def _train(tmp_path, name, run):
    return train(run, tmp_path / name / "policy.pt", tmp_path / name / "curve.parquet",
                 progress=False)


def test_same_seed_same_curve_and_checkpoint(tmp_path):
    run = tiny_run(episodes=5)
    out = _train(tmp_path, "a", run)
    _train(tmp_path, "b", run)
    a = pd.read_parquet(tmp_path / "a" / "curve.parquet")
    b = pd.read_parquet(tmp_path / "b" / "curve.parquet")
    assert list(a.columns) == list(CURVE_COLUMNS) and len(a) == 5
    cols = [c for c in a.columns if c != "wall_seconds"]
    pd.testing.assert_frame_equal(a[cols], b[cols])
    assert a["env_steps"].tolist() == [8, 16, 24, 32, 40]
    assert a["val_return"].notna().tolist() == [False, True, False, True, True]
    assert out["best_episode"] in (1, 3, 4)
    assert a.loc[a.episode == out["best_episode"], "val_return"].item() == pytest.approx(
        out["val_return"])
    assert a["epsilon"].tolist() == [run.train.epsilon(e) for e in range(5)]
    model, loaded, meta = load_policy(tmp_path / "a" / "policy.pt", task="go_to_position",
                                      variant="dgql", config_hash=run.hash)
    assert loaded == run and not model.training and meta["best_episode"] == out["best_episode"]
    data = torch.load(tmp_path / "a" / "policy.pt", weights_only=True)
    assert set(data) >= {"state_dict", "config", "config_hash", "best_episode", "val_return",
                         "format_version", "versions"}
    c = _train(tmp_path, "c", dataclasses.replace(run, seed=1))
    assert c is not None
    other = pd.read_parquet(tmp_path / "c" / "curve.parquet")
    assert not other["collective_return"].equals(a["collective_return"])


@pytest.mark.parametrize("over", [
    dict(reward="shared", exploration="joint", eps_start=0.99, eps_min=0.05, eps_decay=0.01,
         grad_clip=1.0),
    dict(backend="pyg"),
    dict(n_agents_range=(3, 5), num_envs=1),
])
def test_variants_train(tmp_path, over):
    run = tiny_run(episodes=5, **over)
    out = _train(tmp_path, "v", run)
    curve = pd.read_parquet(tmp_path / "v" / "curve.parquet")
    assert len(curve) == 5 and out["grad_steps"] > 0
    assert curve["td_loss"].dropna().map(math.isfinite).all()


def test_obstacle_task_trains(tmp_path):
    out = _train(tmp_path, "o", tiny_run(task="obstacle_avoidance", episodes=2))
    assert math.isfinite(out["val_return"])


@pytest.mark.parametrize("backend", ["dense", "pyg"])
def test_non_finite_loss_raises(tmp_path, monkeypatch, backend):
    real = train_mod.td_loss
    monkeypatch.setattr(train_mod, "td_loss", lambda q, a, y: real(q, a, y) * float("nan"))
    monkeypatch.setattr(train_mod.FusedGATUpdate, "__call__",
                        lambda self, *args, **kw: torch.tensor(float("nan")))
    with pytest.raises(FloatingPointError, match="non-finite TD loss at gradient step"):
        _train(tmp_path, "nan", tiny_run(backend=backend))


def test_non_finite_q_values_raise():
    trainer = Trainer(tiny_run())
    with torch.no_grad():
        trainer.online.head[-1].bias.fill_(float("inf"))
    with pytest.raises(FloatingPointError, match="non-finite Q-values.*episodes 0..1, step 0"):
        trainer.collect(4, [0, 1], validate=False)


def test_bad_checkpoints(tmp_path):
    run = tiny_run()
    path = save_policy(tmp_path / "p.pt", GraphQNetwork(run.model), run, 3, -1.0)
    with pytest.raises(CheckpointError, match="not found"):
        load_policy(tmp_path / "missing.pt")
    trunc = tmp_path / "trunc.pt"
    trunc.write_bytes(path.read_bytes()[:200])
    with pytest.raises(CheckpointError, match="trunc.pt"):
        load_policy(trunc)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(2)}, foreign)
    with pytest.raises(CheckpointError, match="foreign.pt.*format"):
        load_policy(foreign)
    with pytest.raises(CheckpointError, match="p.pt.*task 'go_to_position'.*obstacle"):
        load_policy(path, task="obstacle_avoidance")
    with pytest.raises(CheckpointError, match="p.pt.*variant 'dgql'.*k3"):
        load_policy(path, variant="k3")
    with pytest.raises(CheckpointError, match="config_hash"):
        load_policy(path, config_hash="0" * 16)
    model, loaded, meta = load_policy(path, task="go_to_position", variant="dgql")
    assert loaded == run and meta["best_episode"] == 3


def test_flat_adam_equals_torch_adam_bitwise():
    from swarmscale.train import FlatAdam

    torch.manual_seed(0)
    a = torch.nn.Parameter(torch.randn(50))
    b = torch.nn.Parameter(a.detach().clone())
    ours = FlatAdam(a, lr=1e-3)
    ref = torch.optim.Adam([b], lr=1e-3, foreach=False)
    for _ in range(20):
        g = torch.randn(50)
        a.grad, b.grad = g.clone(), g.clone()
        ours.step()
        ref.step()
    assert torch.equal(a, b)


@pytest.mark.parametrize("task", ["go_to_position", "obstacle_avoidance"])
def test_force_env_is_bit_identical_to_swarm_env(task):
    """The lean VMAS step equals vmas.Environment.step, contacts and obstacle included."""
    from swarmscale.env import SwarmEnv
    from swarmscale.train import ForceSwarmEnv

    cfg = dataclasses.replace(tiny_run(task=task).task, max_steps=100)
    a, b = SwarmEnv(cfg, 10, 3), ForceSwarmEnv(cfg, 10, 3)
    assert torch.equal(a.reset([1, 2, 3]), b.reset([1, 2, 3]))
    gen = torch.Generator().manual_seed(0)
    closest = nearest_obstacle = math.inf
    for t in range(100):
        # drive the swarm to the goal (through the obstacle) with random jitter: contacts
        act = torch.where(torch.rand(3, 10, generator=gen) < 0.7, torch.tensor(5),  # (-1, +1)
                          torch.randint(0, 9, (3, 10), generator=gen))
        (oa, ra), (ob, rb) = a.step(act), b.step(act)
        assert torch.equal(oa, ob) and torch.equal(ra, rb), f"step {t}"
        pos = a.positions()
        gap = torch.cdist(pos, pos) + torch.eye(10) * 1e9
        closest = min(closest, float(gap.min()))
        if cfg.has_obstacle:
            to_obstacle = torch.linalg.vector_norm(pos - torch.tensor(cfg.obstacle_center), dim=-1)
            nearest_obstacle = min(nearest_obstacle, float(to_obstacle.min()))
    assert torch.equal(a.positions(), b.positions())
    assert closest < 2 * cfg.agent_radius + 0.01  # agents did touch: collisions were exercised
    if cfg.has_obstacle:
        assert nearest_obstacle < cfg.obstacle_radius + cfg.agent_radius + 0.01


@pytest.mark.slow
def test_go_to_position_learns(tmp_path):
    """~200 episodes (faster epsilon decay, else paper settings): greedy beats random."""
    from swarmscale.config import load_config, validate_config
    from swarmscale.env import SwarmEnv
    from swarmscale.execute import DecentralisedPolicy
    from swarmscale.tasks import goal_distance

    study = validate_config(load_config(["config/config.yaml"]))
    run = study.run("go_to_position", "dgql", 0)
    run = dataclasses.replace(run, train=dataclasses.replace(
        run.train, episodes=200, eps_decay=0.01))
    out = train(run, tmp_path / "policy.pt", tmp_path / "curve.parquet", progress=False)
    assert out["wall_seconds"] < 300
    model, _, _ = load_policy(tmp_path / "policy.pt", task="go_to_position")
    policy = DecentralisedPolicy(model)
    seeds = [2_000_000 + e for e in range(16)]  # start states no run has seen
    goal = torch.tensor(run.task.goal)
    final = {}
    for name in ("greedy", "random"):
        env = SwarmEnv(run.task, 10, len(seeds))
        obs = env.reset(seeds)
        gen = torch.Generator().manual_seed(0)
        for _ in range(run.task.max_steps):
            act = (policy.act(obs, run.model.k) if name == "greedy"
                   else torch.randint(0, 9, obs.shape[:2], generator=gen))
            obs, _ = env.step(act)
        final[name] = goal_distance(obs[..., :2], goal).mean().item()
    assert final["greedy"] < 0.5 * final["random"], final
