"""Training throughput: swarmscale's DGQL loop vs a straightforward reference loop.

Both run the same paper settings (Table 2: N = 10, k = 5, one GAT layer of 32,
batch 32, one gradient step per collected swarm transition, target update
every 200 gradient steps, per-agent epsilon-greedy, Adam 1e-3) for the same
number of episodes, each in its own subprocess with one thread, so that the
peak RSS of one does not pollute the other (each child reports its own
``resource.getrusage(RUSAGE_SELF).ru_maxrss``).

* **swarmscale**: :class:`swarmscale.train.Trainer` as ``train()`` runs it
  (``num_envs`` episodes per VMAS batch, tensor replay with stored neighbour
  indices, dense/hand-derived GAT learning step, validation included).
* **reference**: the obvious implementation -- one unbatched VMAS environment
  (``num_envs = 1``), k-NN edges built with Python loops every step, a Python
  list of PyG ``Data`` objects as replay, ``Batch.from_data_list`` for every
  gradient step, PyG layers forward and autograd backward (no validation).

The figure of merit is paper-faithful episodes per wall second (environment
and learning together); the ratio is swarmscale's over the reference's.
``swarmscale bench train`` (the CLI) calls :func:`main`.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import resource
import subprocess
import sys
import time
from typing import Any

import torch

from swarmscale.config import RunConfig, load_config, validate_config

__all__ = ["main", "reference_train", "run", "run_child"]


def _paper_run(task: str, episodes: int | None, configs: list[str] | None) -> RunConfig:
    """The main variant's seed-0 run of the config (episodes replaced unless None).

    The config is the repository's ``config/config.yaml`` with ``configs``
    merged on top in order, as ``snakemake --configfile`` does.
    """
    import dataclasses
    from pathlib import Path

    base = Path(__file__).resolve().parents[2] / "config/config.yaml"
    if not base.is_file():
        base = Path("config/config.yaml")
    study = validate_config(load_config([base, *(configs or [])]))
    run = study.run(task, study.variants[0], 0)
    if episodes is None:
        return run
    return dataclasses.replace(run, train=dataclasses.replace(run.train, episodes=episodes))


def _knn_edges_python(pos: list[list[float]], k: int) -> torch.Tensor:
    """k-NN edges (j -> i) with Python loops, as a naive implementation builds them."""
    n = len(pos)
    src, dst = [], []
    for i in range(n):
        dists = []
        for j in range(n):
            if j != i:
                dx, dy = pos[i][0] - pos[j][0], pos[i][1] - pos[j][1]
                dists.append((math.hypot(dx, dy), j))
        dists.sort()
        for _, j in dists[:k]:
            src.append(j)
            dst.append(i)
    return torch.tensor([src, dst], dtype=torch.long)


def reference_train(run: RunConfig) -> dict[str, Any]:
    """The straightforward DGQL loop (see the module docstring) at ``run``'s settings.

    Returns:
        env_steps, grad_steps and wall_seconds of the run.
    """
    from torch_geometric.data import Batch, Data

    from swarmscale.env import SwarmEnv
    from swarmscale.model import GraphQNetwork

    cfg, mcfg = run.train, run.model
    torch.manual_seed(run.seed)
    gen = torch.Generator().manual_seed(run.seed)
    online = GraphQNetwork(mcfg)
    target = copy.deepcopy(online).eval()
    opt = torch.optim.Adam(online.parameters(), lr=cfg.lr)
    env = SwarmEnv(run.task, cfg.n_agents, 1)
    replay: list[tuple[Data, torch.Tensor, torch.Tensor, Data]] = []
    env_steps = grad_steps = 0
    start = time.perf_counter()
    for episode in range(cfg.episodes):
        obs = env.reset([10_000_000 + episode])[0]  # (N, 6)
        eps = cfg.epsilon(episode)
        edges = _knn_edges_python(obs[:, :2].tolist(), mcfg.k)
        for _ in range(run.task.max_steps):
            online.eval()
            with torch.no_grad():
                greedy = online(obs, edges).argmax(-1)
            explore = torch.rand(cfg.n_agents, generator=gen) < eps
            random = torch.randint(mcfg.n_actions, (cfg.n_agents,), generator=gen)
            actions = torch.where(explore, random, greedy)
            next_obs, reward = env.step(actions.unsqueeze(0))
            next_obs, reward = next_obs[0], reward[0]
            next_edges = _knn_edges_python(next_obs[:, :2].tolist(), mcfg.k)
            replay.append((Data(x=obs, edge_index=edges), actions, reward,
                           Data(x=next_obs, edge_index=next_edges)))
            if len(replay) > cfg.buffer_capacity:
                replay.pop(0)
            env_steps += 1
            if len(replay) >= cfg.learning_starts:
                idx = torch.randint(len(replay), (cfg.batch_size,), generator=gen).tolist()
                items = [replay[i] for i in idx]
                b_obs = Batch.from_data_list([it[0] for it in items])
                b_next = Batch.from_data_list([it[3] for it in items])
                b_act = torch.cat([it[1] for it in items])
                b_rew = torch.cat([it[2] for it in items])
                online.train()
                with torch.no_grad():
                    y = b_rew + cfg.gamma * target(b_next.x, b_next.edge_index).max(-1).values
                q = online(b_obs.x, b_obs.edge_index).gather(1, b_act.unsqueeze(1)).squeeze(1)
                loss = torch.nn.functional.mse_loss(q, y)
                opt.zero_grad()
                loss.backward()
                opt.step()
                grad_steps += 1
                if grad_steps % cfg.target_update == 0:
                    target.load_state_dict(online.state_dict())
            obs, edges = next_obs, next_edges
    return {"env_steps": env_steps, "grad_steps": grad_steps,
            "wall_seconds": time.perf_counter() - start}


def _fast_train(run: RunConfig) -> dict[str, Any]:
    from swarmscale.train import Trainer

    start = time.perf_counter()
    trainer = Trainer(run)
    trainer.fit(progress=False)
    return {"env_steps": trainer.env_steps, "grad_steps": trainer.grad_steps,
            "wall_seconds": time.perf_counter() - start}


def run_child(which: str, task: str, episodes: int, config: list[str] | None) -> dict[str, Any]:
    """Run one implementation in this process (1 thread) and report its figures."""
    torch.set_num_threads(1)
    run_cfg = _paper_run(task, episodes, config)
    cpu0 = time.process_time()
    out = _fast_train(run_cfg) if which == "swarmscale" else reference_train(run_cfg)
    out["train_cpu_seconds"] = time.process_time() - cpu0
    wall = out["wall_seconds"]
    usage = resource.getrusage(resource.RUSAGE_SELF)
    out.update(
        implementation=which, task=task, episodes=episodes,
        cpu_seconds=usage.ru_utime + usage.ru_stime,
        env_steps_per_s=out["env_steps"] / wall, grad_steps_per_s=out["grad_steps"] / wall,
        episodes_per_s=episodes / wall,
        peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    )
    return out


def run(
    episodes: int = 20, task: str = "go_to_position", config: list[str] | None = None,
    reference_episodes: int | None = None,
) -> dict[str, Any]:
    """Benchmark both implementations, each in its own subprocess.

    Args:
        episodes: Episodes of the swarmscale run.
        task: Task name.
        config: Config files merged on top of the repository's ``config/config.yaml``.
        reference_episodes: Episodes of the reference run (default: ``episodes``).

    Returns:
        ``{"swarmscale": {...}, "reference": {...}, "speedup": ratio of episodes/s,
        "seconds_per_1000_episodes": {...}}``.
    """
    results: dict[str, Any] = {}
    for which, eps in (("swarmscale", episodes), ("reference", reference_episodes or episodes)):
        cmd = [sys.executable, "-m", "swarmscale.bench_train", "--child", which,
               "--episodes", str(eps), "--task", task]
        for path in config or []:
            cmd += ["--configfile", str(path)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"bench_train child {which} failed:\n{proc.stderr[-2000:]}")
        results[which] = json.loads(proc.stdout.strip().splitlines()[-1])
    fast, ref = results["swarmscale"], results["reference"]
    results["speedup"] = fast["episodes_per_s"] / ref["episodes_per_s"]
    results["seconds_per_1000_episodes"] = {
        k: 1000.0 / results[k]["episodes_per_s"] for k in ("swarmscale", "reference")
    }
    # CPU seconds of the training loop per episode: robust when other jobs share the cores
    results["cpu_speedup"] = (ref["train_cpu_seconds"] / ref["episodes"]) / (
        fast["train_cpu_seconds"] / fast["episodes"])
    results["cpu_seconds_per_1000_episodes"] = {
        k: 1000.0 * results[k]["train_cpu_seconds"] / results[k]["episodes"]
        for k in ("swarmscale", "reference")
    }
    return results


def main(argv: list[str] | None = None) -> int:
    """Command line: print the throughput table (or, with --child, one JSON line)."""
    parser = argparse.ArgumentParser(prog="swarmscale bench train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=None,
                        help="episodes of the swarmscale run (default: the config's "
                             "train.episodes, i.e. one full paper run: 1000)")
    parser.add_argument("--reference-episodes", type=int, default=30,
                        help="episodes of the reference loop (default 30: its cost per "
                             "episode is constant, ~0.8 s here)")
    parser.add_argument("--task", default="go_to_position")
    parser.add_argument("--configfile", dest="config", action="append", default=None,
                        metavar="YAML",
                        help="config merged on top of config/config.yaml (repeatable, as "
                             "snakemake --configfile)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--child", choices=("swarmscale", "reference"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    for flag, value in (("--episodes", args.episodes),
                        ("--reference-episodes", args.reference_episodes)):
        if value is not None and value < 1:
            parser.error(f"{flag}: must be >= 1, got {value}")
    if args.episodes is None:
        args.episodes = _paper_run(args.task, None, args.config).train.episodes
    if args.child:
        print(json.dumps(run_child(args.child, args.task, args.episodes, args.config)))
        return 0
    res = run(args.episodes, args.task, args.config, args.reference_episodes)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"DGQL training throughput, task {args.task}, paper settings, 1 thread")
    print(f"{'':12s} {'episodes':>8s} {'env steps/s':>12s} {'grad steps/s':>13s} "
          f"{'wall s':>8s} {'s/1000 ep':>10s} {'cpu s/1000 ep':>14s} {'peak RSS MB':>12s}")
    for which in ("swarmscale", "reference"):
        r = res[which]
        print(f"{which:12s} {r['episodes']:8d} {r['env_steps_per_s']:12.0f} "
              f"{r['grad_steps_per_s']:13.0f} {r['wall_seconds']:8.1f} "
              f"{res['seconds_per_1000_episodes'][which]:10.0f} "
              f"{res['cpu_seconds_per_1000_episodes'][which]:14.0f} {r['peak_rss_mb']:12.0f}")
    print(f"speedup (paper-faithful episodes per wall second): {res['speedup']:.1f}x; "
          f"per CPU second of the training loop: {res['cpu_speedup']:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
