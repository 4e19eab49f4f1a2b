"""Tiny synthetic tables with the swarmscale column contract (shared by the report tests)."""

from __future__ import annotations

import numpy as np
import pandas as pd

TASKS = ("go_to_position", "obstacle_avoidance")
SIZES = (10, 15, 18, 20, 22, 25, 29)


def _identity(task, variant, seed):
    return dict(task=task, variant=variant, seed=np.int64(seed), k=5, layers=1,
                aggregator="gat", n_train=10)


def eval_table(seeds=(0, 1, 2, 3), sizes=SIZES, episodes=12, trend=True, variants=None,
               rng_seed=0, greedy_slope=0.0):
    """One row per evaluation episode, paired over N: episode e has one start centre.

    dgql degrades with N (0.01 per agent, accelerating by 0.03 per agent beyond 20) if
    ``trend``, else is flat. ``greedy`` is deterministic (identical rows for every seed)
    with slope ``greedy_slope``; ``random`` is noisy per seed. The obstacle distance and
    the dispersion follow the swarm's geometry alone, the same for every policy, so the
    crowding control must call their trends "explained by geometry".
    """
    rng = np.random.default_rng(rng_seed)
    variants = variants or {"dgql": seeds, "random": seeds, "greedy": seeds}
    rows = []
    for task in TASKS:
        obst = task == "obstacle_avoidance"
        centre = rng.normal(0, 0.1, size=(episodes, 2)) + (0.6, -0.6)
        ep_effect = rng.normal(0, 0.02, size=episodes)  # shared by every seed, N and policy
        greedy = {(n, ep): 0.6 + greedy_slope * (n - 10) + ep_effect[ep]
                  + rng.normal(0, 0.01) for n in sizes for ep in range(episodes)}
        geometry = {(n, ep): rng.normal(0, 0.003) for n in sizes for ep in range(episodes)}
        for variant, vseeds in variants.items():
            for seed in vseeds:
                offset = rng.normal(0, 0.01)
                for n in sizes:
                    for ep in range(episodes):
                        init = 1.5 + 0.05 * np.sin(ep) + 0.002 * n
                        learned = variant not in ("random", "greedy")
                        if variant == "random":
                            term = 1.6 + rng.normal(0, 0.05)
                        elif variant == "greedy":
                            term = greedy[(n, ep)]
                        elif trend:
                            term = (0.1 + 0.01 * (n - 10) + 0.03 * max(0, n - 20) + offset
                                    + ep_effect[ep] + rng.normal(0, 0.005))
                        else:
                            term = 0.3 + offset + ep_effect[ep] + rng.normal(0, 0.02)
                        jitter = rng.normal(0, 0.002) if learned else 0.0
                        rows.append(dict(
                            **_identity(task, variant, seed), n_agents=n, episode=ep,
                            episode_seed=1_000_000 + ep, start_x=centre[ep, 0],
                            start_y=centre[ep, 1],
                            terminal_distance=term, initial_distance=init,
                            **{"return": -term * n * 100},
                            obstacle_collisions=0.0 if obst else np.nan,
                            obstacle_contacts=(float(rng.poisson(0.1)) if learned else 0.0)
                            if obst else np.nan,
                            frac_in_goal=0.5, time_to_threshold=40.0, path_length=1.5,
                            agent_contacts=3, min_separation=0.1,
                            mean_min_obstacle_distance=(0.3 + 0.01 * n + geometry[(n, ep)]
                                                        + jitter) if obst else np.nan,
                            dispersion=0.05 * np.sqrt(n) * (1 + 0.02 * n) + geometry[(n, ep)]
                            + jitter,
                        ))
    return pd.DataFrame(rows)


def train_table(seeds=(0, 1, 2, 3), episodes=200, onset=(60, 120), rng_seed=1):
    """One row per training episode; the return rises as a sigmoid centred on ``onset[task]``."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    for task, centre in zip(TASKS, onset, strict=True):
        for seed in seeds:
            for ep in range(episodes):
                ret = -100 + 80 / (1 + np.exp(-(ep - centre) / 5)) + rng.normal(0, 2)
                rows.append(dict(**_identity(task, "dgql", seed), episode=ep,
                                 collective_return=ret,
                                 td_loss=np.nan if ep == 0 else 1 / (1 + ep) + rng.normal(0, 1e-3),
                                 epsilon=max(0.01, np.exp(-1e-3 * ep)), env_steps=100 * (ep + 1),
                                 grad_steps=100 * ep, wall_seconds=0.1 * ep,
                                 val_return=ret if ep % 10 == 9 else np.nan))
    return pd.DataFrame(rows)


def positions_table(sizes=(15, 20, 25, 29, 26), steps=20, episodes=2, rng_seed=2):
    """Agent positions of dgql for a few episodes, moving from the start area to the goal."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    for task in TASKS:
        for n in sizes:
            for ep in range(episodes):
                start = np.array([0.6, -0.6]) + rng.normal(0, 0.1, size=(n, 2))
                for t in range(steps):
                    frac = t / (steps - 1)
                    pos = start * (1 - frac) + np.array([-0.8, 0.8]) * frac
                    pos = pos + rng.normal(0, 0.02, size=pos.shape)
                    for a in range(n):
                        rows.append(dict(task=task, variant="dgql", seed=np.int64(0),
                                         n_agents=n, episode=ep, step=t, agent=a,
                                         x=np.float32(pos[a, 0]), y=np.float32(pos[a, 1])))
    return pd.DataFrame(rows)


def bench_table():
    """Cost benchmark rows: N sweep, d sweep and k sweep on one device, both paths."""
    rows = []
    grid = ([(n, 32, 5) for n in (10, 20, 40, 80)] + [(20, d, 5) for d in (16, 64, 128)]
            + [(20, 32, k) for k in (3, 8, 10)])
    for path in ("centralised", "decentralised"):
        for n, d, k in grid:
            e = n * k
            theory = 1 * (n * d * d + e * d)
            med = 1e-5 + 2e-9 * theory * (1.5 if path == "decentralised" else 1.0)
            rows.append(dict(path=path, device="cpu", n_agents=n, hidden=d, k=k, layers=1,
                             aggregator="gat", median_s=med, iqr_s=med * 0.1,
                             per_agent_s=med / n, n_edges=e, theory_cost=float(theory),
                             messages_per_agent=k, bytes_per_agent=4 * k * d,
                             fit_a=2e-9, fit_b=1e-5, fit_r2=0.99))
    return pd.DataFrame(rows)
