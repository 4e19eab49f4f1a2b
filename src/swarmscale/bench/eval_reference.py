"""The evaluation job as it was at commit 31661be: the reference of ``swarmscale bench eval``.

:func:`reference_evaluate_group` is :func:`swarmscale.evaluation.evaluate.evaluate_group`
as it stood before the seed-stacked evaluation, kept so that one benchmark run
can time both on the same machine (the way ``bench train`` keeps a reference
loop). It differs from today's job in exactly four places, each the thing
the new job changed:

1. every seed's network acts on its own block of the VMAS batch through
   :class:`~swarmscale.policy.execute.DecentralisedPolicy` (per-agent ego
   graphs through the PyG layers), one call per seed and step
   (:func:`rollout_blocks`, a copy of that version's);
2. one job, and one VMAS batch per size, per (task, variant): the learned
   policy, the random and the greedy baseline are three jobs;
3. the greedy baseline is played once per seed (8 identical plays);
4. each MCAP file is written by logging the SDK's message objects on its
   typed channels (``SceneUpdateChannel``, ``PosesInFrameChannel``), which
   converts every object once more inside ``log``; the messages are built per
   (seed, N), also where two files hold the same episodes.

Everything else (policy resolution, metrics, Parquet files, the MCAP
messages and metadata) is the same code as today's job, so the two write the
same Parquet values and the same MCAP bytes wherever they play the same
actions (the benchmark checks and prints this). Not for the DAG: library code
never imports this module.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from swarmscale.config import BASELINES, EvalConfig, StudyConfig
from swarmscale.evaluation.evaluate import (
    _check_sizes,
    episode_seeds,
    episodes_frame,
    positions_frame,
    resolve_policy,
)
from swarmscale.evaluation.metrics import episode_metrics
from swarmscale.evaluation.trajectories import (
    EPISODE_GAP_STEPS,
    METADATA_NAME,
    SCENE_TOPIC,
    STATE_TOPIC,
    Scene,
    checked_positions,
    scene_messages,
)
from swarmscale.policy.baselines import make_baseline
from swarmscale.sim.env import ForceSwarmEnv
from swarmscale.tables import (
    EVAL_SCHEMA,
    POSITIONS_SCHEMA,
    atomic_path,
    package_versions,
    provenance,
    write_table,
)

__all__ = ["reference_evaluate_group", "reference_write_trajectories", "rollout_blocks"]


@torch.no_grad()
def rollout_blocks(policies, task, n_agents: int, seeds: list[int]):
    """One VMAS batch per (task, variant, N), one ``act`` call per seed's block and step.

    Shapes:
        output: positions (T + 1, P * E, N, 2), rewards (T, P * E, N); block j = rows j*E..
    """
    e = len(seeds)
    env = ForceSwarmEnv(task, n_agents, num_envs=e * len(policies))
    obs = env.reset(list(seeds) * len(policies))
    positions = [env.positions().clone()]
    rewards = []
    for _ in range(task.max_steps):
        actions = torch.cat(
            [p.act(obs[j * e:(j + 1) * e], k) for j, (p, k) in enumerate(policies)]
        )
        obs, reward = env.step(actions)
        positions.append(env.positions().clone())
        rewards.append(reward.clone())
    return torch.stack(positions), torch.stack(rewards)


def reference_write_trajectories(path: str | Path, positions: np.ndarray, scene: Scene, *,
                                 metadata: Mapping[str, Any]) -> Path:
    """The MCAP writer at 31661be: SDK message objects logged on the SDK's typed channels.

    Shapes:
        positions: (T + 1, B, N, 2)
    """
    import foxglove
    from foxglove.channels import PosesInFrameChannel, SceneUpdateChannel
    from foxglove.mcap import MCAPWriteOptions

    path = Path(path)
    pos = checked_positions(positions)
    steps, episodes, n = pos.shape[0] - 1, pos.shape[1], pos.shape[2]
    meta = {k: v if isinstance(v, str) else json.dumps(v, sort_keys=True) for k, v in
            metadata.items()}
    meta["versions"] = json.dumps(package_versions(), sort_keys=True)
    meta["time_layout"] = json.dumps({
        "log_time_ns": "(episode * (T + 1 + gap) + step) * dt * 1e9",
        "T": steps, "gap": EPISODE_GAP_STEPS, "dt": scene.dt, "episodes": episodes,
        "n_agents": n,
    })
    ctx = foxglove.Context()
    options = MCAPWriteOptions(profile="", compression_threads=0)
    with atomic_path(path) as tmp:
        writer = foxglove.open_mcap(tmp, allow_overwrite=True, context=ctx,
                                    writer_options=options)
        try:
            scene_ch = SceneUpdateChannel(SCENE_TOPIC, context=ctx)
            state_ch = PosesInFrameChannel(STATE_TOPIC, context=ctx)
            writer.write_metadata(METADATA_NAME, meta)
            for ns, update, poses in scene_messages(pos, scene):
                scene_ch.log(update, log_time=ns)
                state_ch.log(poses, log_time=ns)
        finally:
            writer.close()
    return path


def _reference_write_outputs(run, task, ev: EvalConfig, n_agents, seeds, positions, episodes,
                             extra, outs) -> None:
    record = min(ev.record_episodes, ev.episodes)
    pos_df = positions_frame(run, n_agents, positions, record)
    meta = provenance(run.to_dict(), evaluate=dataclasses.asdict(ev), n_agents=n_agents,
                      episode_seeds=seeds, **extra)
    with contextlib.ExitStack() as stack:
        staged = [stack.enter_context(atomic_path(p)) for p in outs]
        write_table(episodes, staged[0], EVAL_SCHEMA, meta)
        write_table(pos_df, staged[1], POSITIONS_SCHEMA, meta)
        reference_write_trajectories(
            staged[2], positions.numpy(), Scene.of(task, ev.goal_radius),
            metadata={
                "task": task.name, "variant": run.variant, "seed": int(run.seed),
                "n_agents": n_agents, "episodes": ev.episodes, "episode_seeds": seeds,
                "config": run.to_dict(), "config_hash": run.hash,
                "evaluate": dataclasses.asdict(ev),
                **{k: v for k, v in extra.items() if v is not None},
            },
        )


def reference_evaluate_group(
    study: StudyConfig, task: str, variant: str,
    outputs: Mapping[tuple[int, int], Sequence[str | Path]],
    policy_paths: Mapping[int, str | Path | None], threads: int | None = 1,
) -> dict[tuple[int, int], pd.DataFrame]:
    """``evaluate_group`` at 31661be: same arguments, same files (see the module docstring)."""
    keys = [(int(s), int(n)) for s, n in outputs]
    _check_sizes(sorted({n for _, n in keys}))
    outs = {(int(s), int(n)): [Path(p) for p in paths] for (s, n), paths in outputs.items()}
    ev = study.evaluate
    sizes = sorted({n for _, n in keys})
    seeds = {n: episode_seeds(ev.seed, ev.episodes) for n in sizes}
    resolved = {s: resolve_policy(study, task, variant, s, policy_paths[s])
                for s in sorted({s for s, _ in keys})}
    task_cfg = study.task_config(task, variant).for_evaluation()
    if threads is not None:
        torch.set_num_threads(int(threads))
    results = {}
    e = ev.episodes
    for n in sizes:
        block = [s for s in sorted(resolved) if (s, n) in outs]
        policies = [
            (make_baseline(variant, resolved[s][1].task, s) if variant in BASELINES
             else resolved[s][0], resolved[s][1].model.k)
            for s in block
        ]
        positions, rewards = rollout_blocks(policies, task_cfg, n, seeds[n])
        for j, s in enumerate(block):
            _, run, extra = resolved[s]
            pos, rew = positions[:, j * e:(j + 1) * e], rewards[:, j * e:(j + 1) * e]
            metrics = episode_metrics(pos, rew, task_cfg, ev)
            episodes = episodes_frame(run, task_cfg, n, seeds[n], metrics)
            _reference_write_outputs(run, task_cfg, ev, n, seeds[n], pos.contiguous(), episodes,
                                     extra, outs[(s, n)])
            results[(s, n)] = episodes
    return results
