"""Zero-shot evaluation (Section 5.2): trained policies and baselines at every swarm size.

For every (variant, seed, N) it covers, a job loads the trained policy (or
builds the baseline), runs ``evaluate.episodes`` greedy episodes with ``N``
agents and decentralised execution (Algorithm 2) and writes three files:

* ``episodes.parquet``: one row per episode, :data:`~swarmscale.tables.EVAL_SCHEMA`;
* ``positions.parquet``: every step (start state included) of the first
  ``evaluate.record_episodes`` episodes, :data:`~swarmscale.tables.POSITIONS_SCHEMA`;
* ``trajectories.mcap``: every episode, for Foxglove (:mod:`swarmscale.evaluation.trajectories`).

Episode seeds: episode ``e`` starts from the seed ``evaluate.seed + e``
(:func:`episode_seeds`) at every swarm size N, whatever the variant and
training seed. The seed fixes the swarm's start centre
(:func:`swarmscale.sim.tasks.start_centre`); the square grid of N agents is laid
around it. So every policy of a task meets the same start states at a given
(N, e), and episode ``e`` starts from the same centre at every N: a
difference between sizes is the swarm size's, not a different draw of start
states (the comparison over N is paired). The centre is stored in every row
(``start_x``, ``start_y``). Start states do not depend on the task name
either, only on the task's spawn distribution. With ``evaluate.starts:
authors`` episode ``e`` starts instead from the authors' test centre ``e`` of
the task (:func:`episode_starts`; :mod:`swarmscale.starts`), again the same at
every N, and ``episode_seed`` is null.

:func:`evaluate_task` is the one entry point: it evaluates several variants,
seeds and sizes of one task in one process (:func:`evaluate_group` is one
variant; one (seed, N) is the special case ``swarmscale evaluate`` runs, with
:func:`job_paths`). The per-job imports and checkpoint loads are paid once,
and every size is ONE VMAS batch of all the variants (that share an
evaluation task) and all their seeds (:func:`rollout_players`): VMAS's step
cost is mostly Python work per pair of entities, nearly flat in the batch
size. Above ``evaluate.batch_blocks`` blocks (a job of many seeds and
variants) a size is played in near-equal batches of at most that many
(:func:`split_batches`), which bounds the job's memory and moves no value.
Within the batch (:func:`plan_players`):

* learned networks of one architecture act in one seed-stacked forward
  (:class:`swarmscale.evaluation.stacked.StackedPolicy`); a seed's episodes
  are bitwise those it plays alone;
* a deterministic baseline (:data:`swarmscale.policy.baselines.DETERMINISTIC_BASELINES`,
  greedy) is played once per (task, N, episode): its episodes do not depend
  on the seed, so every seed's files are written from that one play, with
  the seed in their identity columns (the table keeps one row per seed, as
  before; docs/METRICS.md);
* any other policy (the random baseline, whose generator is seeded per seed;
  the authors' test graph) acts on its own block.

The three files of every (variant, seed, N) are written from that play; the
MCAP messages are encoded once per block played
(:class:`swarmscale.evaluation.trajectories.Recording`).

Inputs are validated before any compute (swarm size, task, variant,
checkpoint file, task and variant of the checkpoint), and the three outputs
are first written under temporary names and renamed only when all are
complete: an error leaves existing outputs untouched and creates none.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import gc
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
from torch import Tensor

from swarmscale.config import BASELINES, ConfigError, EvalConfig, RunConfig, StudyConfig, TaskConfig
from swarmscale.evaluation.metrics import episode_metrics
from swarmscale.evaluation.trajectories import Recording, Scene, write_recording
from swarmscale.policy.baselines import DETERMINISTIC_BASELINES, Policy, make_baseline
from swarmscale.sim.env import ForceSwarmEnv, SwarmEnv
from swarmscale.sim.tasks import start_centre
from swarmscale.tables import (
    EVAL_SCHEMA,
    POSITIONS_SCHEMA,
    atomic_path,
    provenance,
    sha256_file,
    write_table,
)

log = logging.getLogger(__name__)

def episode_seeds(base: int, episodes: int) -> list[int]:
    """Start-state seeds of a job's episodes: ``base + e`` for ``e < episodes``.

    The same at every swarm size, for every variant and training seed: episode
    ``e`` is paired across N and across policies.

    Raises:
        ConfigError: If ``episodes`` is not positive.
    """
    if int(episodes) < 1:
        raise ConfigError(f"evaluate.episodes: must be >= 1, got {episodes}")
    return [int(base) + e for e in range(int(episodes))]


def episode_starts(task: TaskConfig, ev: EvalConfig) -> tuple[list[int] | None, Tensor | None]:
    """The start of every episode of a job: ``(seeds, None)`` or ``(None, centres)``.

    ``evaluate.starts: suite``: the seeds of :func:`episode_seeds` (the centres
    follow from them); ``authors``: the first ``evaluate.episodes`` of the
    authors' test centres of the task, as float32.

    Shapes:
        centres: (episodes, 2) float32

    Raises:
        ConfigError: If the authors' table has no or too few centres for the task.
    """
    if ev.starts == "suite":
        return episode_seeds(ev.seed, ev.episodes), None
    from swarmscale.starts import authors_test_starts

    table = authors_test_starts().get(task.name, [])
    if len(table) < ev.episodes:
        raise ConfigError(f"evaluate.starts: authors has {len(table)} start(s) for {task.name}, "
                          f"evaluate.episodes is {ev.episodes}")
    return None, torch.tensor(table[:ev.episodes], dtype=torch.float32)


@torch.no_grad()
def rollout(
    policy: Policy, task: TaskConfig, n_agents: int, seeds: list[int] | None, k: int,
    env: SwarmEnv | None = None, centres: Tensor | None = None,
) -> tuple[Tensor, Tensor]:
    """Run one batch of greedy episodes to ``task.max_steps``.

    Args:
        policy: Anything with ``act(obs, k)``.
        task: The task.
        n_agents: Swarm size N.
        seeds: One start-state seed per episode (the batch size B), or None with ``centres``.
        k: Neighbours per agent, passed to the policy.
        env: An existing environment of this task, size and batch to reuse.
        centres: One start centre per episode instead of seeds.

    Shapes:
        centres: (B, 2) -> positions (T + 1, B, N, 2) float32 with the start state at
        index 0, rewards (T, B, N) float32
    """
    if env is None:
        env = SwarmEnv(task, n_agents, num_envs=len(seeds if centres is None else centres))
    obs = env.reset(seeds, centres)
    positions = [env.positions().clone()]
    rewards = []
    for _ in range(task.max_steps):
        actions = policy.act(obs, k)
        obs, reward = env.step(actions)
        positions.append(env.positions().clone())
        rewards.append(reward.clone())
    return torch.stack(positions), torch.stack(rewards)


@dataclasses.dataclass(frozen=True)
class Player:
    """A policy acting on ``blocks`` consecutive blocks of a shared VMAS batch.

    A block is one copy of the E evaluation episodes. A per-seed policy plays
    one block; a :class:`~swarmscale.evaluation.stacked.StackedPolicy` of S
    seeds plays S blocks in one call.
    """

    policy: Policy
    """Anything with ``act(obs, k)`` over its ``blocks * E`` environments."""
    k: int
    """Neighbours per agent, passed to the policy."""
    blocks: int = 1
    """Blocks of E environments the policy acts on, in order."""


@torch.no_grad()
def rollout_players(
    players: Sequence[Player], task: TaskConfig, n_agents: int, seeds: list[int] | None,
    centres: Tensor | None = None,
) -> tuple[Tensor, Tensor]:
    """Episodes of several players in ONE VMAS batch, each on its own consecutive blocks.

    Every block plays the same ``seeds``; a player acts on (and only sees) its
    blocks' environments. VMAS's cost per step is largely Python work per
    pair of entities, nearly flat in the batch size, so this is cheaper than
    one batch per player, with the same values (environments do not
    interact). The world is stepped by :class:`~swarmscale.sim.env.ForceSwarmEnv`,
    bit-identical to :class:`SwarmEnv` and cheaper per step.

    Args:
        players: The players, in block order.
        task: The task.
        n_agents: Swarm size N.
        seeds: The E start-state seeds every block plays (None with ``centres``).
        centres: Or the E start centres every block plays (``evaluate.starts: authors``).

    Shapes:
        centres: (E, 2); output: positions (T + 1, P * E, N, 2), rewards (T, P * E, N)
        with P the total blocks; block j = rows j*E..(j + 1)*E - 1
    """
    e = len(seeds) if centres is None else len(centres)
    total = sum(pl.blocks for pl in players)
    env = ForceSwarmEnv(task, n_agents, num_envs=e * total)
    if centres is None:
        obs = env.reset(list(seeds) * total)
    else:
        obs = env.reset(centres=centres.repeat(total, 1))
    bounds = np.cumsum([0] + [pl.blocks * e for pl in players]).tolist()
    positions = [env.positions().clone()]
    rewards = []
    for _ in range(task.max_steps):
        actions = torch.cat([pl.policy.act(obs[a:b], pl.k)
                             for pl, a, b in zip(players, bounds, bounds[1:], strict=False)])
        obs, reward = env.step(actions)
        positions.append(env.positions().clone())
        rewards.append(reward.clone())
    return torch.stack(positions), torch.stack(rewards)


def rollout_blocks(
    policies: Sequence[tuple[Policy, int]], task: TaskConfig, n_agents: int,
    seeds: list[int] | None, centres: Tensor | None = None,
) -> tuple[Tensor, Tensor]:
    """Episodes of several policies in ONE VMAS batch: block ``j`` is policy ``j``.

    :func:`rollout_players` with one block per ``(policy, k)``.

    Args:
        policies: ``(policy, k)`` per block.
        task: The task.
        n_agents: Swarm size N.
        seeds: The E start-state seeds every policy plays (None with ``centres``).
        centres: Or the E start centres every policy plays.

    Shapes:
        centres: (E, 2) -> positions (T + 1, P * E, N, 2), rewards (T, P * E, N); block j =
        rows j*E..
    """
    return rollout_players([Player(p, k) for p, k in policies], task, n_agents, seeds, centres)


def plan_players(variant: str, policies: Sequence[tuple[Policy, int]]
                 ) -> tuple[list[Player], list[int]]:
    """How the per-seed policies of one variant play a size, sharing what they can.

    * a deterministic baseline (:data:`~swarmscale.policy.baselines.DETERMINISTIC_BASELINES`)
      plays one block for all its seeds;
    * learned networks that :meth:`~swarmscale.evaluation.stacked.StackedPolicy.of`
      can stack act in one forward over all their blocks;
    * anything else (the random baseline, the authors' test graph) plays one
      block per seed.

    Args:
        variant: The variant.
        policies: ``(policy, k)`` per training seed, in seed order.

    Returns:
        The players, and per entry of ``policies`` the index of the block (among
        these players' blocks) that holds its episodes.
    """
    if variant in DETERMINISTIC_BASELINES:
        return [Player(*policies[0])], [0] * len(policies)
    from swarmscale.evaluation.stacked import StackedPolicy

    ks = {k for _, k in policies}
    stacked = StackedPolicy.of([p for p, _ in policies]) if len(ks) == 1 else None
    if stacked is None:
        return [Player(p, k) for p, k in policies], list(range(len(policies)))
    return [Player(stacked, ks.pop(), len(policies))], list(range(len(policies)))


def resolve_policy(
    study: StudyConfig, task: str, variant: str, seed: int, policy_path: str | Path | None
) -> tuple[Policy, RunConfig, dict[str, Any]]:
    """The policy of a job, the run config its rows describe and provenance extras.

    Learned variants load ``policy_path`` (task and variant checked by
    :func:`swarmscale.policy.checkpoint.load_policy`); baselines are built from the
    registry with the study's default model and training config as identity.

    Raises:
        ConfigError: Unknown task or variant.
        CheckpointError: Missing, unreadable or mismatched checkpoint (names the file).
    """
    if task not in study.task_configs:
        raise ConfigError(f"task: {task!r} is not in study.tasks {study.tasks}")
    if variant in BASELINES:
        if policy_path:
            log.warning("variant %s is a baseline; ignoring policy_path %s", variant, policy_path)
        run = RunConfig(study.task_configs[task], study.model, study.train, variant, int(seed))
        return make_baseline(variant, run.task, int(seed)), run, {"policy": variant}
    if variant not in study.variant_overrides:
        raise ConfigError(f"variant: unknown variant {variant!r}")
    from swarmscale.policy.checkpoint import CheckpointError, load_policy
    from swarmscale.policy.execute import execution_policy

    if not policy_path:
        raise CheckpointError(f"variant {variant!r} needs a checkpoint; policy_path is empty")
    path = Path(policy_path)
    model, run, meta = load_policy(path, task=task, variant=variant)
    if int(meta.get("seed", run.seed)) != int(seed):
        raise CheckpointError(f"{path}: checkpoint is of seed {meta.get('seed')}, expected {seed}")
    expected = study.run(task, variant, seed).hash
    if meta.get("config_hash") != expected:
        log.warning(
            "%s: checkpoint config_hash %s differs from the current config's %s; "
            "the rows describe the checkpoint's config", path, meta.get("config_hash"), expected,
        )
    extra = {
        "policy": str(path), "policy_sha256": sha256_file(path),
        "policy_config_hash": meta.get("config_hash"),
        "best_episode": meta.get("best_episode"), "val_return": meta.get("val_return"),
        "policy_imported": (meta.get("extra") or {}).get("imported"),  # source of an import
    }
    return execution_policy(model), run, extra


def episodes_frame(
    run: RunConfig, task: TaskConfig, n_agents: int, seeds: list[int] | None,
    metrics: dict[str, Tensor], centres: Tensor | None = None,
) -> pd.DataFrame:
    """One EVAL_SCHEMA row per episode of ``task`` (the task played, which sets the centres).

    The start centres come from the seeds, or are given (``centres``, with ``seeds`` None:
    ``episode_seed`` is then null).
    """
    b = len(seeds) if centres is None else len(centres)
    cols: dict[str, Any] = {k: [v] * b for k, v in run.identity().items()}
    cols["n_agents"] = [int(n_agents)] * b
    cols["episode"] = list(range(b))
    cols["episode_seed"] = list(seeds) if centres is None else pd.array([None] * b, "Int64")
    if centres is None:
        centres = torch.stack([start_centre(task, s) for s in seeds])
    centres = centres.numpy().astype(np.float64)
    cols["start_x"], cols["start_y"] = centres[:, 0], centres[:, 1]
    for name, values in metrics.items():
        cols[name] = values.numpy()
    return pd.DataFrame(cols)


def positions_frame(run: RunConfig, n_agents: int, positions: Tensor, record: int) -> pd.DataFrame:
    """POSITIONS_SCHEMA rows of the first ``record`` episodes, ordered episode, step, agent.

    Shapes:
        positions: (T + 1, B, N, 2)
    """
    pos = positions[:, :record].numpy().astype(np.float32)  # (T+1, R, N, 2)
    t1, r, n, _ = pos.shape
    pos = pos.transpose(1, 0, 2, 3)  # (R, T+1, N, 2)
    e, s, a = np.meshgrid(np.arange(r), np.arange(t1), np.arange(n), indexing="ij")
    rows = r * t1 * n
    return pd.DataFrame({
        "task": [run.task.name] * rows,
        "variant": [run.variant] * rows,
        "seed": np.full(rows, int(run.seed), dtype=np.int64),
        "n_agents": np.full(rows, int(n_agents), dtype=np.int64),
        "episode": e.reshape(-1).astype(np.int64),
        "step": s.reshape(-1).astype(np.int32),
        "agent": a.reshape(-1).astype(np.int32),
        "x": pos[..., 0].reshape(-1),
        "y": pos[..., 1].reshape(-1),
    })


def _check_sizes(sizes: list[int]) -> None:
    bad = [n for n in sizes if n < 2]
    if bad:
        raise ValueError(f"n_agents: a swarm needs at least 2 agents, got {bad}")
    if len(set(sizes)) != len(sizes):
        raise ValueError(f"n_agents: duplicate swarm sizes in {sizes}")


def _write_outputs(
    run: RunConfig, task: TaskConfig, ev: EvalConfig, n_agents: int, seeds: list[int] | None,
    positions: Tensor, episodes: pd.DataFrame, extra: dict[str, Any], outs: list[Path],
    recording: Recording,
) -> None:
    """Stage the three outputs of one size under temporary names, then rename all three.

    ``recording`` holds the MCAP messages of ``positions`` (:meth:`Recording.of`).
    """
    record = min(ev.record_episodes, ev.episodes)
    pos_df = positions_frame(run, n_agents, positions, record)
    meta = provenance(
        run.to_dict(), evaluate=dataclasses.asdict(ev), n_agents=n_agents,
        episode_seeds=seeds, **extra,
    )
    with contextlib.ExitStack() as stack:  # renamed together, only when all three are written
        staged = [stack.enter_context(atomic_path(p)) for p in outs]
        write_table(episodes, staged[0], EVAL_SCHEMA, meta)
        write_table(pos_df, staged[1], POSITIONS_SCHEMA, meta)
        write_recording(
            staged[2], recording,
            metadata={
                "task": task.name, "variant": run.variant, "seed": int(run.seed),
                "n_agents": n_agents, "episodes": recording.episodes,
                "episode_seeds": None if seeds is None else seeds[:recording.episodes],
                "config": run.to_dict(), "config_hash": run.hash,
                "evaluate": dataclasses.asdict(ev),
                **{k: v for k, v in extra.items() if v is not None},
            },
        )


def evaluate_task(
    study: StudyConfig,
    task: str,
    outputs: Mapping[tuple[str, int, int], Sequence[str | Path]],
    policy_paths: Mapping[tuple[str, int], str | Path | None],
    threads: int | None = 1,
) -> dict[tuple[str, int, int], pd.DataFrame]:
    """Evaluate several variants and seeds of one task at several sizes, in one process.

    Writes the three files of every (variant, seed, N). Per size, every
    variant whose evaluation task is the same (baselines and variants without
    task overrides share the study's) plays in ONE VMAS batch
    (:func:`rollout_players`): the seeds of a learned variant act in one
    seed-stacked forward, a deterministic baseline plays one block for all its
    seeds (:func:`plan_players`). The values are those of one job per
    (variant, seed): environments do not interact.

    Args:
        study: The validated study config.
        task: Task name.
        outputs: (variant, seed, N) -> (episodes.parquet, positions.parquet,
            trajectories.mcap).
        policy_paths: (variant, seed) -> checkpoint of a learned variant (None or
            empty for baselines).
        threads: Torch intra-op threads (None: leave as is).

    Returns:
        (variant, seed, N) -> its episodes table (as written).

    Raises:
        ValueError, ConfigError, CheckpointError: On bad inputs, before any
            compute and before anything is written.
    """
    outs = {(str(v), int(s), int(n)): [Path(p) for p in paths]
            for (v, s, n), paths in outputs.items()}
    _check_sizes(sorted({n for _, _, n in outs}))
    every = [p for paths in outs.values() for p in paths]
    if any(len(paths) != 3 for paths in outs.values()) or len(set(every)) != len(every):
        raise ValueError("outputs: need three distinct paths per (variant, seed, N)")
    pairs = sorted({(v, s) for v, s, _ in outs})
    missing = [pair for pair in pairs if pair not in policy_paths]
    if missing:
        raise ValueError(f"policy_paths: no entry for (variant, seed) {missing}")
    ev: EvalConfig = study.evaluate
    sizes = sorted({n for _, _, n in outs})
    seeds, centres = episode_starts(study.task_config(task), ev)  # the same at every N
    resolved = {(v, s): resolve_policy(study, task, v, s, policy_paths[(v, s)]) for v, s in pairs}
    # each variant's task as the study defines it (its task overrides, e.g. another obstacle
    # radius, included) in its evaluation form (eval_max_steps); a checkpoint trained under
    # another task config is flagged by resolve_policy's config_hash warning
    variants = list(dict.fromkeys(v for v, _ in pairs))
    task_cfgs = {v: study.task_config(task, v).for_evaluation() for v in variants}
    worlds: dict[TaskConfig, list[str]] = {}  # variants that can share a VMAS batch
    for v in variants:
        worlds.setdefault(task_cfgs[v], []).append(v)
    if threads is not None:
        torch.set_num_threads(int(threads))
    results = {}
    for n in sizes:
        for task_cfg, group in worlds.items():
            results.update(_evaluate_size(study, task_cfg, n, seeds, group, resolved, outs,
                                          centres))
    return results


def _evaluate_size(
    study: StudyConfig, task_cfg: TaskConfig, n: int, seeds: list[int] | None,
    variants: list[str],
    resolved: Mapping[tuple[str, int], tuple[Policy, RunConfig, dict[str, Any]]],
    outs: Mapping[tuple[str, int, int], list[Path]], centres: Tensor | None = None,
) -> dict[tuple[str, int, int], pd.DataFrame]:
    """Play size ``n`` of ``variants`` (one evaluation task) in one VMAS batch; write their files.

    Args:
        study: The validated study config.
        task_cfg: The variants' common task, in its evaluation form.
        n: Swarm size N.
        seeds: The episode seeds every block plays (None with ``centres``).
        variants: The variants of this batch.
        resolved: (variant, seed) -> :func:`resolve_policy`'s policy, run config, extras.
        outs: (variant, seed, N) -> its three output paths.
        centres: The start centres every block plays (``evaluate.starts: authors``).

    Returns:
        (variant, seed, N) -> its episodes table, for this size.
    """
    ev = study.evaluate
    chosen: list[tuple[str, list[int]]] = []  # (variant, its seeds played at this size)
    for v in variants:
        block = [s for (v2, s) in resolved if v2 == v and (v, s, n) in outs]
        if block:
            log.info("evaluating %s/%s seeds=%s at N=%d: %d episodes each", task_cfg.name, v,
                     block, n, ev.episodes)
            chosen.append((v, block))
    scene = Scene.of(task_cfg, ev.goal_radius)
    results: dict[tuple[str, int, int], pd.DataFrame] = {}
    for batch in split_batches(chosen, ev.batch_blocks):
        results.update(_play_batch(study, task_cfg, n, seeds, batch, resolved, outs, scene,
                                   centres))
        release_memory()
    return results


def release_memory() -> None:
    """Free what a played batch left behind and give it back to the operating system.

    A played VMAS world is a reference cycle holding its tensors (Python's collector
    counts objects, not bytes, so it may wait many sizes), and glibc keeps freed heap
    pages of varying sizes in its arenas. Without this the decisive study's
    Obstacle-Avoidance evaluation job (17 sizes of 65 blocks) peaked at 4.3 GB; with it,
    the memory after each size stays flat (docs/PERFORMANCE.md). ``malloc_trim`` is
    glibc's; elsewhere only the collection runs.
    """
    gc.collect()
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):  # not glibc
        pass


def split_batches(chosen: Sequence[tuple[str, list[int]]], batch_blocks: int
                  ) -> list[list[tuple[str, list[int]]]]:
    """Cut a size's (variant, seeds) into VMAS batches of at most ``batch_blocks`` blocks.

    A block is one seed's E episodes, except that a deterministic baseline plays
    one block for all its seeds (never cut). With B blocks in all, the batches
    are ``ceil(B / batch_blocks)`` of near-equal size, in the given order, a
    variant's seeds cut where a batch is full. Values do not depend on the cut
    (environments do not interact, and a stacked forward is bitwise per seed);
    memory does: an evaluation job's peak grows with the blocks of one batch.

    Args:
        chosen: (variant, its seeds in seed order) in play order.
        batch_blocks: The most blocks in one batch (``evaluate.batch_blocks``).

    Returns:
        The batches, each a list of (variant, seeds).
    """
    units = [(v, ss, 1 if v in DETERMINISTIC_BASELINES else len(ss)) for v, ss in chosen]
    total = sum(b for _, _, b in units)
    if total == 0:
        return []
    n_batches = -(-total // batch_blocks)
    target = -(-total // n_batches)  # near-equal: no batch above this, none above the cap
    batches: list[list[tuple[str, list[int]]]] = [[]]
    room = target
    for v, ss, _ in units:
        if v in DETERMINISTIC_BASELINES:  # one block, all its seeds: never cut
            if room == 0:
                batches.append([])
                room = target
            batches[-1].append((v, list(ss)))
            room -= 1
            continue
        rest = list(ss)
        while rest:
            if room == 0:
                batches.append([])
                room = target
            take, rest = rest[:room], rest[room:]
            batches[-1].append((v, take))
            room -= len(take)
    return batches


def _play_batch(
    study: StudyConfig, task_cfg: TaskConfig, n: int, seeds: list[int] | None,
    batch: Sequence[tuple[str, list[int]]],
    resolved: Mapping[tuple[str, int], tuple[Policy, RunConfig, dict[str, Any]]],
    outs: Mapping[tuple[str, int, int], list[Path]], scene: Scene, centres: Tensor | None,
) -> dict[tuple[str, int, int], pd.DataFrame]:
    """Play one VMAS batch of (variant, seeds) at size ``n``; write their files."""
    ev, e = study.evaluate, study.evaluate.episodes
    players: list[Player] = []
    where: dict[tuple[str, int], int] = {}  # (variant, seed) -> its block in the batch
    for v, block in batch:
        # learned policies are stateless; a baseline starts afresh in every job (its
        # generator from the job's seed), exactly as in a one-size job
        policies = [(make_baseline(v, resolved[(v, s)][1].task, s) if v in BASELINES
                     else resolved[(v, s)][0], resolved[(v, s)][1].model.k) for s in block]
        plan, index = plan_players(v, policies)
        offset = sum(pl.blocks for pl in players)
        players += plan
        where.update({(v, s): offset + i for s, i in zip(block, index, strict=True)})
    if not players:  # none of these variants is evaluated at this size
        return {}
    positions, rewards = rollout_players(players, task_cfg, n, seeds, centres)
    results = {}
    for b in sorted(set(where.values())):  # metrics and MCAP messages once per block played
        rows = slice(b * e, (b + 1) * e)
        metrics = episode_metrics(positions[:, rows], rewards[:, rows], task_cfg, ev)
        pos = positions[:, rows].contiguous()
        shown = e if ev.mcap_episodes is None else min(ev.mcap_episodes, e)
        recording = Recording.of(pos[:, :shown].numpy(), scene)
        for (v, s), at in where.items():
            if at != b:
                continue
            _, run, extra = resolved[(v, s)]
            episodes = episodes_frame(run, task_cfg, n, seeds, metrics, centres)
            _write_outputs(run, task_cfg, ev, n, seeds, pos, episodes, extra, outs[(v, s, n)],
                           recording)
            results[(v, s, n)] = episodes
    return results


def evaluate_group(
    study: StudyConfig,
    task: str,
    variant: str,
    outputs: Mapping[tuple[int, int], Sequence[str | Path]],
    policy_paths: Mapping[int, str | Path | None],
    threads: int | None = 1,
) -> dict[tuple[int, int], pd.DataFrame]:
    """Evaluate the seeds of one variant at several sizes: :func:`evaluate_task` for one variant.

    Args:
        study: The validated study config.
        task: Task name.
        variant: Variant name (learned) or a baseline name.
        outputs: (seed, N) -> (episodes.parquet, positions.parquet, trajectories.mcap).
        policy_paths: seed -> checkpoint of a learned variant (None or empty for baselines).
        threads: Torch intra-op threads (None: leave as is).

    Returns:
        (seed, N) -> its episodes table (as written).

    Raises:
        ValueError, ConfigError, CheckpointError: On bad inputs, before any
            compute and before anything is written.
    """
    missing = sorted({int(s) for s, _ in outputs} - {int(s) for s in policy_paths})
    if missing:
        raise ValueError(f"policy_paths: no entry for seed(s) {missing}")
    out = evaluate_task(
        study, task, {(variant, int(s), int(n)): paths for (s, n), paths in outputs.items()},
        {(variant, int(s)): p for s, p in policy_paths.items()}, threads=threads)
    return {(s, n): df for (_, s, n), df in out.items()}


def job_paths(out_dir: str | Path) -> tuple[Path, Path, Path]:
    """The DAG's three output names of one (seed, N) job in ``out_dir`` (``swarmscale evaluate``).

    Returns:
        (``episodes.parquet``, ``positions.parquet``, ``trajectories.mcap``) under ``out_dir``.
    """
    out = Path(out_dir)
    return out / "episodes.parquet", out / "positions.parquet", out / "trajectories.mcap"
