"""DGQL training: TD target, target sync, epsilon, determinism, seed stacking, errors."""

import dataclasses
import math

import pandas as pd
import pytest
import torch

from swarmscale.config import ModelConfig, RunConfig, TaskConfig, TrainConfig
from swarmscale.learn.train import (
    Trainer,
    td_loss,
    td_target,
    train,
    train_episode_seed,
    train_seeds,
)
from swarmscale.policy.checkpoint import CheckpointError, load_policy, save_policy
from swarmscale.policy.model import GraphQNetwork
from swarmscale.tables import TRAIN_SCHEMA


def tiny_run(task="go_to_position", variant="dgql", seed=0, reward="individual", **train_over):
    task_cfg = TaskConfig(name=task, max_steps=8, reward=reward,
                          obstacle_center=(-0.1, 0.1) if task != "go_to_position" else None)
    over = dict(episodes=4, n_agents=4, num_envs=2, validate_every=2, validation_episodes=2,
                target_update=5, compile=False)  # eager here; tests/learn/test_optim.py compiles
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
    snapshot = lambda: trainer.learner.target.clone()  # noqa: E731
    changes = []
    before = snapshot()
    for _ in range(23):
        trainer.learn(1)
        now = snapshot()
        changes.append(not torch.equal(now, before))
        before = now
        if changes[-1]:
            assert torch.equal(now, trainer.learner.online)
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


def test_exploration_modes():
    trainer = Trainer(tiny_run(exploration="joint"))
    greedy = torch.zeros(1, 200, 6, dtype=torch.int64)
    acts = trainer._explore(greedy, torch.full((200,), 0.5))[0]
    explored = (acts != 0).any(dim=1)
    # joint: an explored swarm draws all agents at random (some may pick 0 by chance)
    assert 0.3 < explored.float().mean() < 0.7
    trainer = Trainer(tiny_run())
    acts = trainer._explore(greedy, torch.tensor([0.0] * 100 + [1.0] * 100))[0]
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


@pytest.mark.slow
def test_same_seed_same_curve_and_checkpoint(tmp_path):
    run = tiny_run(episodes=5)
    out = _train(tmp_path, "a", run)
    _train(tmp_path, "b", run)
    a = pd.read_parquet(tmp_path / "a" / "curve.parquet")
    b = pd.read_parquet(tmp_path / "b" / "curve.parquet")
    assert list(a.columns) == TRAIN_SCHEMA.names and len(a) == 5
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
def test_non_finite_loss_raises_naming_the_seed(tmp_path, monkeypatch, backend):
    from swarmscale.learn import step as step_mod

    real = step_mod.td_loss
    monkeypatch.setattr(step_mod, "td_loss", lambda q, a, y: real(q, a, y) * float("nan"))
    with pytest.raises(FloatingPointError,
                       match="non-finite TD loss at gradient step 0 of seed 0"):
        _train(tmp_path, "nan", tiny_run(backend=backend))


def test_non_finite_q_values_raise():
    trainer = Trainer([tiny_run(seed=s) for s in (0, 5)])
    trainer.learner.online[1, -9:] = float("inf")  # seed 5's output bias
    with pytest.raises(FloatingPointError,
                       match="non-finite Q-values.*episodes 0..1, step 0, seed 5"):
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


def _stored_actions(trainer, index):
    """Every action seed ``index`` of a trainer has taken (its replay, in order)."""
    ring = trainer.replay.rings[trainer.cfg.n_agents]
    order = (ring.start + torch.arange(ring.size)) % ring.alloc
    return ring.data["actions"][index, order]


@pytest.mark.slow
def test_a_seed_alone_equals_the_same_seed_among_eight(tmp_path):
    """Seed 3 trained alone and inside seeds 0..7: same actions, same curve rows (eager)."""
    over = dict(episodes=20, validate_every=4)
    alone = Trainer(tiny_run(seed=3, **over))
    rows_alone = alone.fit()[0].rows
    together = Trainer([tiny_run(seed=s, **over) for s in range(8)])
    results = together.fit()
    rows_together = results[3].rows
    assert together.grad_steps == alone.grad_steps > 100  # it learned throughout
    assert torch.equal(_stored_actions(alone, 0), _stored_actions(together, 3))
    assert len(rows_alone) == len(rows_together) == 20
    for a, b in zip(rows_alone, rows_together, strict=True):
        for key in ("episode", "seed", "epsilon", "env_steps", "grad_steps"):
            assert a[key] == b[key], key
        for key in ("collective_return", "td_loss", "val_return"):
            assert (math.isnan(a[key]) and math.isnan(b[key])) or a[key] == pytest.approx(
                b[key], rel=1e-5, abs=1e-5), key
    assert torch.equal(alone.learner.online[0], together.learner.online[3])
    others = [r.rows[-1]["collective_return"] for r in results]
    assert len(set(others)) == 8  # the seeds did differ


def test_train_seeds_writes_every_seed_as_train_does(tmp_path):
    runs = [tiny_run(seed=s, episodes=5) for s in (1, 0)]
    paths = [(tmp_path / f"s{r.seed}" / "policy.pt", tmp_path / f"s{r.seed}" / "curve.parquet")
             for r in runs]
    out = train_seeds(runs, [p for p, _ in paths], [c for _, c in paths], progress=False)
    assert [o["episodes"] for o in out] == [5, 5]
    single = _train(tmp_path, "single", runs[0])
    stacked = pd.read_parquet(paths[0][1])
    alone = pd.read_parquet(tmp_path / "single" / "curve.parquet")
    cols = [c for c in stacked.columns if c != "wall_seconds"]
    pd.testing.assert_frame_equal(stacked[cols], alone[cols])
    assert stacked["seed"].unique().tolist() == [1]
    assert pd.read_parquet(paths[1][1])["seed"].unique().tolist() == [0]
    model, loaded, meta = load_policy(paths[0][0], task="go_to_position", variant="dgql")
    assert loaded == runs[0] and meta["best_episode"] == single["best_episode"]
    assert meta["extra"]["seeds_in_job"] == [1, 0]


def test_pyg_backend_is_eager_only():
    from swarmscale.config import ConfigError

    with pytest.raises(ConfigError, match="backend: pyg runs eager only"):
        TrainConfig(backend="pyg")
    assert TrainConfig(backend="pyg", compile=False).backend == "pyg"


def test_runs_that_cannot_train_together_are_refused(tmp_path):
    with pytest.raises(ValueError, match="share task, variant and config; seed 1"):
        Trainer([tiny_run(seed=0), tiny_run(seed=1, lr=1e-2)])
    with pytest.raises(ValueError, match="duplicate seeds"):
        Trainer([tiny_run(seed=0), tiny_run(seed=0)])
    with pytest.raises(ValueError, match="scale-aware.*one seed per Trainer"):
        Trainer([tiny_run(seed=s, n_agents_range=(3, 5), num_envs=1) for s in (0, 1)])
    with pytest.raises(ValueError, match="2 runs need as many policy and curve paths"):
        train_seeds([tiny_run(seed=0), tiny_run(seed=1)], ["a"], ["b"])


def test_scale_aware_seeds_train_one_after_the_other(tmp_path):
    runs = [tiny_run(seed=s, episodes=3, n_agents_range=(3, 5), num_envs=1) for s in (0, 1)]
    out = train_seeds(runs, [tmp_path / f"p{s}.pt" for s in (0, 1)],
                      [tmp_path / f"c{s}.parquet" for s in (0, 1)], progress=False)
    alone = _train(tmp_path, "alone", runs[1])
    assert out[1]["val_return"] == alone["val_return"] and len(out) == 2


def _target_rows(trainer, monkeypatch):
    """Spy on the learner: the row count R of every target forward (S, R, N, ...)."""
    rows, q_values = [], trainer.learner.q_values

    def spy(flat, obs, nbr):
        if flat is trainer.learner.target:
            rows.append((obs.shape[1], obs.shape[2]))
        return q_values(flat, obs, nbr)

    monkeypatch.setattr(trainer.learner, "q_values", spy)
    return rows


@pytest.mark.slow
def test_scale_aware_target_forward_takes_one_batch_at_a_time(monkeypatch):
    # each call of learn() spreads its 2 x 3 batches over the stored sizes at random; a forward
    # of all of a size's rows would give inductor a new shape per (N, batches of N)
    run = tiny_run(episodes=12, n_agents_range=(3, 6), num_envs=2, updates_per_step=3,
                   batch_size=8, learning_starts=8)
    trainer = Trainer(run)
    rows = _target_rows(trainer, monkeypatch)
    trainer.fit()
    assert len({n for _, n in rows}) >= 3  # several sizes were learnt from
    assert rows and {r for r, _ in rows} == {8}
    assert len(rows) == trainer.grad_steps  # one forward per gradient step


@pytest.mark.slow
def test_one_size_target_forward_covers_every_batch_of_a_step(monkeypatch):
    run = tiny_run(episodes=6, num_envs=2, updates_per_step=3, batch_size=8, learning_starts=8,
                   target_update=6)
    trainer = Trainer(run)
    rows = _target_rows(trainer, monkeypatch)
    trainer.fit()
    assert rows and {r for r, _ in rows} == {2 * 3 * 8}  # the 6 batches of a step, 8 rows each


def test_target_forward_in_batches_is_bitwise_one_forward():
    trainer = Trainer(tiny_run(n_agents_range=(3, 6), batch_size=8))
    gen = torch.Generator().manual_seed(0)
    obs = torch.randn(1, 40, 5, 6, generator=gen)
    nbr = torch.stack([torch.randperm(5, generator=gen)[:3] for _ in range(200)]).view(1, 40, 5, 3)
    whole = trainer.learner.q_values(trainer.learner.target, obs, nbr)
    assert torch.equal(trainer._target_q(obs, nbr), whole)


@pytest.mark.slow
@pytest.mark.parametrize("task", ["go_to_position", "obstacle_avoidance"])
def test_force_env_is_bit_identical_to_swarm_env(task):
    """The lean VMAS step equals vmas.Environment.step, contacts and obstacle included."""
    from swarmscale.sim.env import ForceSwarmEnv, SwarmEnv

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
def test_go_to_position_learns(tmp_path, paper_config, smoke_graphs):
    """100 episodes (faster epsilon decay, else paper settings): greedy beats random.

    At the smoke run's k3 shapes (k = 3, 4 episodes in parallel, 4 validation
    episodes): its four compiled graphs are the smoke ablation's, loaded from
    inductor's cache when the session has built the smoke run.
    """
    from swarmscale.config import validate_config
    from swarmscale.policy.execute import DecentralisedPolicy
    from swarmscale.sim.env import SwarmEnv
    from swarmscale.sim.tasks import goal_distance

    study = validate_config(paper_config())
    run = study.run("go_to_position", "dgql", 0)
    run = dataclasses.replace(
        run, model=dataclasses.replace(run.model, k=3),
        train=dataclasses.replace(run.train, episodes=100, eps_decay=0.02, num_envs=4,
                                  validation_episodes=4))
    out = train(run, tmp_path / "policy.pt", tmp_path / "curve.parquet", progress=False)
    # its time is a benchmark's (swarmscale bench train), not an assertion's
    assert out["episodes"] == 100 and len(pd.read_parquet(tmp_path / "curve.parquet")) == 100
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


def test_authors_epsilon_schedule():
    """max(0.05, 0.99 exp(-0.01 e)) applied after each episode: lagged by one episode."""
    cfg = TrainConfig(eps_start=0.99, eps_min=0.05, eps_decay=0.01, eps_lag=1,
                      exploration="joint")
    assert cfg.epsilon(0) == 0.99 and cfg.epsilon(1) == 0.99
    assert cfg.epsilon(10) == pytest.approx(0.99 * math.exp(-0.09))
    assert cfg.epsilon(299) == pytest.approx(0.99 * math.exp(-2.98))  # still above the floor
    assert cfg.epsilon(300) == 0.05  # the floor from episode 300 on
    assert TrainConfig().epsilon(0) == 1.0  # the paper's schedule is not lagged
    with pytest.raises(ValueError, match="eps_lag"):
        TrainConfig(eps_lag=-1)


def test_target_copy_every_c_environment_steps(monkeypatch):
    """The authors' target update counts environment steps of the whole run."""
    from swarmscale.learn.step import SeedLearner

    syncs = []
    real = SeedLearner.sync_target
    monkeypatch.setattr(SeedLearner, "sync_target", lambda self: (syncs.append(1), real(self)))
    run = tiny_run(target_update=5, target_update_unit="env_steps")  # 4 episodes x 8 steps
    Trainer(run).fit()
    # env steps advance by num_envs = 2: 32 in all, boundaries 5, 10, ..., 30 crossed once each
    assert len(syncs) == 6
    syncs.clear()
    trainer = Trainer(tiny_run(target_update=5))  # gradient steps: one per collected env step
    trainer.fit()
    assert len(syncs) == trainer.grad_steps // 5


def test_final_checkpoint_keeps_the_last_weights(tmp_path):
    run = tiny_run(episodes=4, checkpoint="final")
    _train(tmp_path, "final", run)
    model, _, meta = load_policy(tmp_path / "final" / "policy.pt")
    assert meta["best_episode"] == 3 and meta["extra"]["checkpoint"] == "final"
    (result,) = Trainer(run).fit()  # the same eager run again: its last and best weights
    saved = model.state_dict()
    assert all(torch.equal(saved[k], v) for k, v in result.final_state.items())
    _train(tmp_path, "best", dataclasses.replace(run, train=dataclasses.replace(
        run.train, checkpoint="best")))
    best, _, meta_best = load_policy(tmp_path / "best" / "policy.pt")
    assert all(torch.equal(best.state_dict()[k], v) for k, v in result.best_state.items())
    assert meta_best["best_episode"] == result.best_episode


@pytest.mark.parametrize("compile_", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_authors_network_and_graph_train(tmp_path, compile_):
    """Complete training graph with the (0, 0) edge, agent-index feature, GAT without loops."""
    # the obstacle task at the paper's widths: the graph on which torch 2.13's C++ outer-loop
    # fusion fails (swarmscale.learn.inductor compiles it again without that fusion)
    task = TaskConfig(name="obstacle_avoidance", obstacle_center=(-0.1, 0.1), max_steps=8,
                      index_feature=True, obstacle_radius=0.05, penalty_from="surface",
                      d_thresh=1.0, train_spawn_std=0.0)
    model = ModelConfig(head_layers=1, dropout=0.0, activation="tanh", self_loops=False,
                        train_graph="complete", test_graph="authors", n_obs=7)
    # one validation episode, as many as episodes in parallel: compiled, validation runs the
    # acting forward's graph (three graphs to compile, not four)
    train_cfg = TrainConfig(episodes=4, n_agents=5, num_envs=1, validate_every=2,
                            validation_episodes=1, target_update=5, compile=compile_,
                            target_update_unit="env_steps", checkpoint="final", grad_clip=1.0)
    out = _train(tmp_path, "authors", RunConfig(task, model, train_cfg, "dgql", 0))
    assert out["grad_steps"] > 0 and math.isfinite(out["val_return"])
