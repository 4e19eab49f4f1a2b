"""Training throughput: swarmscale's DGQL loop vs a straightforward reference loop.

Three runs of the same paper settings (Table 2: N = 10, k = 5, one GAT layer
of 32, batch 32, one gradient step per collected swarm transition, target
update every 200 gradient steps, per-agent epsilon-greedy, Adam 1e-3),
interleaved in ONE subprocess with one thread (:func:`run_child`: each next
piece of work goes to the run that has done the smallest fraction of its
episodes, so the three advance together and see the same machine load):

* **swarmscale x 1**: a one-seed job, :class:`swarmscale.learn.train.Trainer` as
  ``train_seeds()`` runs it (``num_envs`` episodes per VMAS batch, tensor
  replay with stored neighbour indices, the compiled generic learning step,
  validation included);
* **swarmscale x S** (default 8): an S-seed job, the seeds stacked as the
  DAG's train rule runs them;
* **reference**: the obvious implementation -- one unbatched VMAS environment
  (``num_envs = 1``), k-NN edges built with Python loops every step, a Python
  list of PyG ``Data`` objects as replay, ``Batch.from_data_list`` for every
  gradient step, PyG layers forward and autograd backward (no validation).

Figures of merit, printed together: (a) paper-faithful episodes per wall
second of the one-seed job over the reference's; (b) per-seed episodes per
wall second of the S-seed job over the one-seed job's; (c) the S-seed job's
peak RSS. The same ratios per CPU second of the training loop are printed
beside them, and the load average before and after: on a shared machine
absolute seconds mean little, interleaved ratios more. The peak RSS is that
of the process holding all three, an upper bound of the S-seed job's.
``swarmscale bench train`` (:mod:`swarmscale.cli`) calls :func:`command`.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import math
import os
import resource
import subprocess
import sys
import time
from collections.abc import Iterator
from typing import Any

import torch

from swarmscale.config import RunConfig, load_config, validate_config

__all__ = ["command", "reference_episodes", "reference_train", "run", "run_child"]


def _paper_run(task: str, episodes: int | None, configs: list[str] | None) -> RunConfig:
    """The main variant's seed-0 run of the config (episodes replaced unless None).

    The config is the repository's ``config/config.yaml`` with ``configs``
    merged on top in order, as ``snakemake --configfile`` does.
    """
    import dataclasses
    from pathlib import Path

    base = Path(__file__).resolve().parents[3] / "config/config.yaml"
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
    counts: dict[str, Any] = {}
    start = time.perf_counter()
    for _ in reference_episodes(run, counts):
        pass
    return {**counts, "wall_seconds": time.perf_counter() - start}


def reference_episodes(run: RunConfig, counts: dict[str, Any]) -> Iterator[int]:
    """:func:`reference_train` one episode at a time; ``counts`` gets env_steps, grad_steps.

    Yields:
        Episodes done.
    """
    from torch_geometric.data import Batch, Data

    from swarmscale.policy.model import GraphQNetwork
    from swarmscale.sim.env import SwarmEnv

    cfg, mcfg = run.train, run.model
    torch.manual_seed(run.seed)
    gen = torch.Generator().manual_seed(run.seed)
    online = GraphQNetwork(mcfg)
    target = copy.deepcopy(online).eval()
    opt = torch.optim.Adam(online.parameters(), lr=cfg.lr)
    env = SwarmEnv(run.task, cfg.n_agents, 1)
    replay: list[tuple[Data, torch.Tensor, torch.Tensor, Data]] = []
    env_steps = grad_steps = 0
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
        counts.update(env_steps=env_steps, grad_steps=grad_steps)
        yield episode + 1


def _swarmscale_batches(run: RunConfig, seeds: int, counts: dict[str, Any]) -> Iterator[int]:
    """A ``seeds``-seed job (built on the first step), one episode batch at a time."""
    from swarmscale.learn.train import Trainer, TrainResult

    trainer = Trainer([dataclasses.replace(run, seed=s) for s in range(seeds)])
    for done in trainer.iterate([TrainResult() for _ in range(seeds)]):
        counts.update(env_steps=trainer.env_steps * seeds, grad_steps=trainer.grad_steps * seeds)
        yield done


def run_child(task: str, episodes: int, reference_episodes_: int, config: list[str] | None,
              seeds: int = 8) -> dict[str, Any]:
    """The three runs interleaved in this process (1 thread); each one's figures.

    Each run is a generator of work units (an episode batch, a reference
    episode); the next unit always goes to the unfinished run that has done
    the smallest fraction of its episodes, so the three advance together
    from start to end and meet the same machine load. ``env_steps``,
    ``grad_steps`` and the per-second figures count every seed's steps;
    ``episodes`` is per seed. ``peak_rss_mb`` is this process's, which holds
    all three at once: an upper bound of each.
    """
    torch.set_num_threads(1)
    run_cfg = _paper_run(task, episodes, config)
    ref_cfg = _paper_run(task, reference_episodes_, config)
    counts: dict[str, dict[str, Any]] = {k: {} for k in ("single", "stacked", "reference")}
    workers = {
        "single": _swarmscale_batches(run_cfg, 1, counts["single"]),
        "stacked": _swarmscale_batches(run_cfg, seeds, counts["stacked"]),
        "reference": reference_episodes(ref_cfg, counts["reference"]),
    }
    total = {"single": episodes, "stacked": episodes, "reference": reference_episodes_}
    done = dict.fromkeys(workers, 0)
    wall = dict.fromkeys(workers, 0.0)
    cpu = dict.fromkeys(workers, 0.0)
    while workers:
        which = min(workers, key=lambda w: done[w] / total[w])
        w0, c0 = time.perf_counter(), time.process_time()
        try:
            done[which] = next(workers[which])
        except StopIteration:
            del workers[which]
        wall[which] += time.perf_counter() - w0
        cpu[which] += time.process_time() - c0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out = {}
    for which, n_seeds, eps in (("single", 1, episodes), ("stacked", seeds, episodes),
                                ("reference", 1, reference_episodes_)):
        c = counts[which]
        out[which] = {
            "implementation": "reference" if which == "reference" else "swarmscale",
            "task": task, "episodes": eps, "seeds": n_seeds, **c,
            "wall_seconds": wall[which], "train_cpu_seconds": cpu[which],
            "env_steps_per_s": c["env_steps"] / wall[which],
            "grad_steps_per_s": c["grad_steps"] / wall[which],
            "seed_episodes_per_s": n_seeds * eps / wall[which], "peak_rss_mb": peak,
        }
    return out


def run(
    episodes: int = 20, task: str = "go_to_position", config: list[str] | None = None,
    reference_episodes: int | None = None, seeds: int = 8,
) -> dict[str, Any]:
    """Benchmark a one-seed job, an S-seed job and the reference, interleaved in a subprocess.

    Args:
        episodes: Episodes per seed of the swarmscale runs.
        task: Task name.
        config: Config files merged on top of the repository's ``config/config.yaml``.
        reference_episodes: Episodes of the reference run (default: ``episodes``).
        seeds: Seeds S of the stacked job.

    Returns:
        ``{"single": {...}, "stacked": {...}, "reference": {...}, "load": {...}}`` plus
        (a) ``speedup`` and ``cpu_speedup`` (one-seed job over reference), (b)
        ``stacking`` and ``cpu_stacking`` (per-seed throughput of the S-seed job over
        the one-seed job), (c) ``stacked_peak_rss_mb``, and ``seconds_per_1000_episodes``.
    """
    load_before = os.getloadavg()
    cmd = [sys.executable, "-m", "swarmscale.cli", "bench", "train", "--child", "--episodes",
           str(episodes), "--reference-episodes", str(reference_episodes or episodes),
           "--task", task, "--seeds", str(seeds)]
    for path in config or []:
        cmd += ["--configfile", str(path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"bench_train child failed:\n{proc.stderr[-2000:]}")
    results: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    results["load"] = {"before": load_before, "after": os.getloadavg()}
    single, stacked, ref = results["single"], results["stacked"], results["reference"]

    def cpu_per_seed_episode(r: dict[str, Any]) -> float:
        return r["train_cpu_seconds"] / (r["seeds"] * r["episodes"])

    results["speedup"] = single["seed_episodes_per_s"] / ref["seed_episodes_per_s"]
    results["cpu_speedup"] = cpu_per_seed_episode(ref) / cpu_per_seed_episode(single)
    results["stacking"] = stacked["seed_episodes_per_s"] / single["seed_episodes_per_s"]
    results["cpu_stacking"] = cpu_per_seed_episode(single) / cpu_per_seed_episode(stacked)
    results["stacked_peak_rss_mb"] = stacked["peak_rss_mb"]
    results["seconds_per_1000_episodes"] = {
        k: 1000.0 / results[k]["seed_episodes_per_s"] for k in ("single", "stacked", "reference")
    }
    results["cpu_seconds_per_1000_episodes"] = {
        k: 1000.0 * cpu_per_seed_episode(results[k]) for k in ("single", "stacked", "reference")
    }
    return results


def command(args: argparse.Namespace) -> int:
    """``swarmscale bench train``: print the throughput table (or, with --child, one JSON line).

    Args:
        args: The parsed flags of :func:`swarmscale.cli.build_parser`'s ``bench train``
            (``episodes``, ``reference_episodes``, ``seeds``, ``task``, ``config``,
            ``json``, ``child``), already checked to be >= 1.
    """
    if args.episodes is None:
        args.episodes = _paper_run(args.task, None, args.config).train.episodes
    if args.child:
        print(json.dumps(run_child(args.task, args.episodes, args.reference_episodes,
                                   args.config, args.seeds)))
        return 0
    res = run(args.episodes, args.task, args.config, args.reference_episodes, args.seeds)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"DGQL training throughput, task {args.task}, paper settings, 1 thread per job; "
          f"load average {res['load']['before'][0]:.2f} before, "
          f"{res['load']['after'][0]:.2f} after (2 cores: > 1 means shared)")
    print(f"{'':16s} {'seeds':>5s} {'ep/seed':>7s} {'env steps/s':>12s} {'grad steps/s':>13s} "
          f"{'wall s':>8s} {'s/1000 ep':>10s} {'cpu s/1000 ep':>14s} {'peak RSS MB':>12s}")
    names = {"single": "swarmscale x 1", "stacked": f"swarmscale x {args.seeds}",
             "reference": "reference"}
    for which in ("single", "stacked", "reference"):
        r = res[which]
        print(f"{names[which]:16s} {r['seeds']:5d} {r['episodes']:7d} {r['env_steps_per_s']:12.0f} "
              f"{r['grad_steps_per_s']:13.0f} {r['wall_seconds']:8.1f} "
              f"{res['seconds_per_1000_episodes'][which]:10.1f} "
              f"{res['cpu_seconds_per_1000_episodes'][which]:14.1f} {r['peak_rss_mb']:12.0f}")
    print("(s/1000 ep: wall, resp. CPU, seconds per 1000 episodes of one seed; the three runs "
          "interleaved in one process, so the peak RSS is that process's: an upper bound)")
    print(f"(a) one seed vs the reference loop: {res['speedup']:.1f}x per wall second, "
          f"{res['cpu_speedup']:.1f}x per CPU second")
    print(f"(b) per-seed throughput, {args.seeds}-seed job vs 1-seed job: {res['stacking']:.2f}x "
          f"per wall second, {res['cpu_stacking']:.2f}x per CPU second")
    print(f"(c) peak RSS of the {args.seeds}-seed job (upper bound): "
          f"{res['stacked_peak_rss_mb']:.0f} MB")
    return 0
