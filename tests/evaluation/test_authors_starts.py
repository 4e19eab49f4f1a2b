"""evaluate.starts: authors replays the authors' test centres, the same at every N."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import torch
from _authors import authors_state_dict

from swarmscale.config import ConfigError, load_config, validate_config
from swarmscale.evaluation.evaluate import evaluate_group, job_paths
from swarmscale.policy.authors import import_policy
from swarmscale.sim.tasks import grid_offsets
from swarmscale.starts import authors_test_starts
from swarmscale.tables import read_metadata

STEPS = 3


@pytest.fixture(scope="module")
def study():
    """The published-policies profile, three-step episodes, all 8 starts."""
    cfg = load_config(["config/config.yaml", "config/published_policies.yaml"])
    cfg["env"]["max_steps"] = STEPS
    cfg["tasks"]["go_to_position"]["eval_max_steps"] = STEPS
    cfg["evaluate"].update(episodes=8, record_episodes=8)
    return validate_config(cfg)


def _evaluate(study, root, task, variant, policy, sizes):
    outputs = {(0, n): job_paths(root / f"n={n}") for n in sizes}
    evaluate_group(study, task, variant, outputs, {0: policy})
    return outputs


@pytest.mark.parametrize("task", ["go_to_position", "obstacle_avoidance"])
def test_replayed_starts_match_the_table_at_every_size(study, tmp_path, task):
    policy = tmp_path / "policy.pt"
    torch.save(authors_state_dict(0), tmp_path / "src.pth")
    import_policy(tmp_path / "src.pth", study.run(task, "dgql", 0), policy)
    sizes = (5, 12)
    outputs = _evaluate(study, tmp_path, task, "dgql", policy, sizes)
    want = np.array(authors_test_starts()[task], dtype=np.float32)  # the authors' float32
    for n in sizes:
        ep_path, pos_path, _ = outputs[(0, n)]
        ep = pd.read_parquet(ep_path)
        assert ep.episode.tolist() == list(range(8))
        assert ep.episode_seed.isna().all()  # no seed drew these starts
        assert np.array_equal(ep[["start_x", "start_y"]].to_numpy(), want.astype(np.float64))
        # step 0 of every episode: the authors' grid around the authors' centre, bit for bit
        pos = pd.read_parquet(pos_path)
        first = pos[pos.step == 0].sort_values(["episode", "agent"])
        xy = first[["x", "y"]].to_numpy().reshape(8, n, 2)
        grid = torch.tensor(want).view(8, 1, 2) + grid_offsets(n, 0.15, "float64")
        assert np.array_equal(xy, grid.numpy())
        meta = read_metadata(ep_path)
        assert json.loads(meta["swarmscale.evaluate"])["starts"] == "authors"
        assert json.loads(meta["swarmscale.policy_imported"])["name"] == "src.pth"


def test_baselines_replay_the_same_starts(study, tmp_path):
    outputs = _evaluate(study, tmp_path, "obstacle_avoidance", "greedy", None, (7,))
    ep = pd.read_parquet(outputs[(0, 7)][0])
    want = np.array(authors_test_starts()["obstacle_avoidance"], dtype=np.float32)
    assert np.array_equal(ep[["start_x", "start_y"]].to_numpy(), want.astype(np.float64))


def test_more_episodes_than_the_authors_played_is_named():
    cfg = load_config(["config/config.yaml", "config/published_policies.yaml"])
    cfg["evaluate"]["episodes"] = 9
    with pytest.raises(ConfigError, match="evaluate.episodes: starts: authors replays the "
                                          "authors' 8 test starts per task, got episodes: 9"):
        validate_config(cfg)


def _authors_loop(net, task_cfg, centre, n, k=5):
    """The authors' test episode written out from the facts of their code: one environment
    (VMAS's own step), every step the graph built agent by agent (torch.topk over the 1-D
    distance row, edges i -> j then j -> i, then (0, 0)), their module's argmax actions."""
    from swarmscale.sim.env import SwarmEnv

    env = SwarmEnv(task_cfg, n, num_envs=1)
    obs = env.reset(centres=torch.tensor([centre], dtype=torch.float32))[0]
    track = [env.positions()[0].clone()]
    for _ in range(task_cfg.max_steps):
        src, dst = [], []
        for i in range(n):
            d = torch.linalg.norm(obs[:, :2] - obs[i, :2], dim=1)
            for j in torch.topk(d, k, largest=False).indices.tolist():
                src += [i, j]
                dst += [j, i]
        edges = torch.tensor([src + [0], dst + [0]])
        with torch.no_grad():
            actions = net(obs, edges).argmax(dim=1)
        obs = env.step(actions.view(1, n))[0][0]
        track.append(env.positions()[0].clone())
    return torch.stack(track)  # (T + 1, N, 2)


def _batched_positions(tmp_path, task, n, steps, episodes, **model):
    """evaluate_group of seeds 0 and 1 under the profile (model keys overridden): positions."""
    cfg = load_config(["config/config.yaml", "config/published_policies.yaml"])
    cfg["env"]["max_steps"] = steps
    cfg["tasks"]["go_to_position"]["eval_max_steps"] = steps
    cfg["evaluate"].update(episodes=episodes, record_episodes=episodes)
    cfg["model"].update(model)
    study = validate_config(cfg)
    tmp_path.mkdir()
    policies = {}
    for seed in (0, 1):
        torch.save(authors_state_dict(seed), tmp_path / f"{seed}.pth")
        policies[seed] = import_policy(tmp_path / f"{seed}.pth", study.run(task, "dgql", seed),
                                       tmp_path / f"policy{seed}.pt")
    outputs = {(s, n): job_paths(tmp_path / f"s{s}") for s in policies}
    evaluate_group(study, task, "dgql", outputs, policies)
    got = {}
    for seed in policies:
        pos = pd.read_parquet(outputs[(seed, n)][1]).sort_values(["episode", "step", "agent"])
        got[seed] = torch.tensor(pos[["x", "y"]].to_numpy()).view(episodes, steps + 1, n, 2)
    return got, study.task_config(task, "dgql").for_evaluation()


@pytest.mark.slow
@pytest.mark.parametrize("task,n", [("go_to_position", 12), ("obstacle_avoidance", 10)])
def test_the_batched_evaluation_is_the_authors_loop_step_for_step(tmp_path, task, n):
    """Two seeds in one VMAS batch (ForceSwarmEnv), the batched topk graph and the suite's
    network give every position of the one-environment, one-agent-at-a-time loop; with the
    index tie order some episodes part from it (so the comparison can fail)."""
    from _authors import AuthorsLayoutNet

    steps, episodes = 6, 8
    got, task_cfg = _batched_positions(tmp_path / "topk", task, n, steps, episodes)
    index, _ = _batched_positions(tmp_path / "index", task, n, steps, episodes,
                                  test_ties="index")
    parted = 0
    for seed in got:
        net = AuthorsLayoutNet().eval()
        net.load_state_dict(authors_state_dict(seed))
        for e, centre in enumerate(authors_test_starts()[task][:episodes]):
            want = _authors_loop(net, task_cfg, centre, n)
            assert torch.equal(got[seed][e], want), (seed, e)
            parted += not torch.equal(index[seed][e], want)
    assert parted > 0, "the index tie order gave the authors' trajectories too: no tie mattered"
