"""DGQL training (Algorithm 1) at the paper's settings (Table 2), several seeds at once.

The loop, as the algorithm reads (for every seed s of the job, side by side)::

    seed s's streams (one place: SeedStreams)
    for each batch of B = num_envs episodes e..e+B-1 (collected together):
        o, G <- reset(train seeds of e..e+B-1); kNN graph of the positions
        for t = 1..T:
            a_i <- epsilon(e)-greedy on Q(o, G; theta)_i         (per agent or joint)
            o', r <- env.step(a); G' <- kNN(o')
            store (o, a, r, o', G, G') for each of the B swarms
            B gradient steps (one per collected swarm transition), each:
                sample 32 transitions; y = r + gamma max_a Q(o', G'; theta^-)
                loss = mean over batch and agents of (Q(o, G; theta)_i[a_i] - y_i)^2
                Adam step; every C = 200 gradient steps: theta^- <- theta
            o, G <- o', G'
        every validate_every episodes: greedy validation; keep the best theta

Choices the paper leaves open (see also docs/DEVIATIONS.md):

* **No terminal mask** in the TD target: episodes only time out at
  ``max_steps`` (the scenario's ``done`` is always false), so the bootstrap is
  always taken -- the time limit is not part of the state.
* **Batched collection**: ``num_envs`` episodes run in one VMAS batch and each
  collected step is followed by ``num_envs`` gradient steps, so the totals
  (1000 episodes x 100 steps = 100k transitions and ~100k gradient steps) are
  the paper's serial loop's. Episode ``e`` keeps its own ``epsilon(e)``.
* **Validation** runs the frozen weights after episode ``e`` greedily on the
  fixed validation seeds ``validation_seed + v``. To cost (almost) nothing it
  runs as extra environments of the *next* training batch's VMAS batch (VMAS
  environments are independent; the validated network is a frozen copy), and
  after the last batch on its own. Greedy action = argmax of the batched
  Q-values, which ``tests/policy/test_execute.py`` shows equal to the decentralised
  execution of Algorithm 2.
* **Seeds**: episode ``e`` of training seed ``s`` starts from
  :func:`train_episode_seed` ``= 10_000_000 + 100_000 s + e``, disjoint from
  the validation (900_000 + v) and evaluation (1_000_000 + ...) seeds.
* Dropout is active in the online network's loss only; acting, validation and
  the target use eval mode.

**Several seeds, one process.** A :class:`Trainer` trains the seeds of one
(task, variant) together: their networks and Adam states are rows of one
:class:`~swarmscale.learn.step.SeedLearner` (``vmap`` over seeds), their
environments share one VMAS batch (seed-major: seed ``s`` owns environments
``s * E .. (s + 1) * E - 1``), their replays one :class:`ReplayBuffer` with a
seed axis. Every random stream is the seed's own (:class:`SeedStreams`), and
every schedule (gradient steps, target syncs, validations) is the same for
all seeds, so a seed's run does not depend on which seeds share the job.
Scale-aware training (``n_agents_range``) draws N per seed and episode batch,
so its seeds cannot share a VMAS batch: it trains one seed per Trainer.

Speed: the learning step is the generic fused step of :mod:`swarmscale.learn.step`
(dense k-NN forms, ``torch.func`` gradients, clipping and Adam, compiled by
inductor with ``train.compile``, as are the target and acting forwards), the
replay stores the graphs as neighbour indices, the target values of all
gradient steps of one collected step are computed in one batched forward (the
target network is constant between syncs; scale-aware: one per sampled batch,
so that each N compiles one target graph), and VMAS's world is stepped
without the per-agent wrapper work (:class:`ForceSwarmEnv`).
"""

from __future__ import annotations

import logging
import math
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import torch
from torch import Tensor

from swarmscale.config import SEEDS_PER_RUN, TRAIN_SEED_BASE, RunConfig
from swarmscale.learn.replay import ReplayBatch, ReplayBuffer
from swarmscale.learn.step import SeedLearner, seeded_init, td_loss
from swarmscale.policy.checkpoint import save_policy
from swarmscale.policy.graph import training_neighbours
from swarmscale.policy.model import GraphQNetwork
from swarmscale.sim.env import ForceSwarmEnv, SwarmEnv
from swarmscale.sim.tasks import goal_distance
from swarmscale.tables import TRAIN_SCHEMA, provenance, write_table

log = logging.getLogger(__name__)

__all__ = [
    "ForceSwarmEnv", "SeedStreams", "TrainResult", "Trainer",
    "td_loss", "td_target", "train", "train_episode_seed", "train_seeds",
]


def train_episode_seed(seed: int, episode: int) -> int:
    """Start-state seed of training episode ``episode`` of training seed ``seed``."""
    if not 0 <= episode < SEEDS_PER_RUN:
        raise ValueError(f"episode: must be in [0, {SEEDS_PER_RUN}), got {episode}")
    if seed < 0:
        raise ValueError(f"seed: must be >= 0, got {seed}")
    return TRAIN_SEED_BASE + SEEDS_PER_RUN * int(seed) + int(episode)


def td_target(rewards: Tensor, next_q: Tensor, gamma: float) -> Tensor:
    """TD target without terminal mask: ``y_i = r_i + gamma * max_a Q'(o', G')_i[a]``.

    Shapes:
        rewards: (..., N); next_q: (..., N, n_actions) -> (..., N)
    """
    return rewards + gamma * next_q.amax(dim=-1)


@dataclass
class SeedStreams:
    """Every random stream of one training seed: the one place where training is seeded.

    ``torch.manual_seed(seed)`` (on a forked global generator) drives network
    initialisation, and the rest of that stream the dropout uniforms of the
    online network's loss -- exactly the stream a one-seed run of earlier
    versions drew them from. The exploration generator drives epsilon draws,
    random actions and swarm-size draws; the replay generator minibatch
    sampling. Start states come from per-episode seeds
    (:func:`train_episode_seed`). No draw of one seed moves another's stream.
    """

    seed: int
    """The training seed."""
    init: Tensor
    """Initial flat parameters (P,)."""
    explore: torch.Generator
    """Epsilon draws, random actions and swarm-size draws."""
    replay: torch.Generator
    """Minibatch sampling."""
    dropout: torch.Generator
    """Dropout uniforms (the seeded stream after initialisation)."""

    @classmethod
    def of(cls, seed: int, net: GraphQNetwork) -> SeedStreams:
        """The streams of ``seed`` for a network of ``net``'s architecture."""
        s = int(seed)
        init, rest = seeded_init(net, s)
        return cls(s, init, torch.Generator().manual_seed(2 * s + 1),
                   torch.Generator().manual_seed(2 * s + 2), rest)


@dataclass
class TrainResult:
    """What a training run of one seed returns besides its files."""

    rows: list[dict[str, Any]] = field(default_factory=list)
    best_state: dict[str, Tensor] | None = None
    final_state: dict[str, Tensor] | None = None
    best_episode: int = -1
    best_val: float = -math.inf
    validations: list[dict[str, float]] = field(default_factory=list)


def _check_stackable(runs: Sequence[RunConfig]) -> None:
    if not runs:
        raise ValueError("runs: need at least one seed to train")
    first = runs[0]
    for r in runs[1:]:
        if (r.task, r.model, r.train, r.variant) != (first.task, first.model, first.train,
                                                       first.variant):
            raise ValueError(
                f"runs: seeds trained together must share task, variant and config; seed "
                f"{r.seed} differs from seed {first.seed}"
            )
    seeds = [r.seed for r in runs]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"runs: duplicate seeds {seeds}")
    if len(runs) > 1 and first.train.n_agents_range is not None:
        raise ValueError(
            "runs: scale-aware training (n_agents_range) draws N per seed, so its seeds "
            "cannot share a VMAS batch; train one seed per Trainer"
        )


class Trainer:
    """DGQL learner and collector for the seeds of one (task, variant).

    Args:
        runs: The resolved job configs, one per seed, equal but for the seed
            (a single run is a one-seed job).
    """

    def __init__(self, runs: RunConfig | Sequence[RunConfig]):
        runs = [runs] if isinstance(runs, RunConfig) else list(runs)
        _check_stackable(runs)
        self.runs = runs
        self.run = runs[0]
        self.cfg = self.run.train
        self.model_cfg = self.run.model
        self.seeds = [int(r.seed) for r in runs]
        net = GraphQNetwork(self.model_cfg)
        self.streams = [SeedStreams.of(s, net) for s in self.seeds]
        init = torch.stack([st.init for st in self.streams])
        self.learner = SeedLearner(net, init, lr=self.cfg.lr, grad_clip=self.cfg.grad_clip,
                                   compile=self.cfg.compile, backend=self.cfg.backend)
        total = self.cfg.episodes * self.run.task.max_steps
        # one swarm size: allocate the whole run's replay at once (growing by doubling would
        # hold the old and the new copy of every seed's storage at the same moment)
        initial = total if self.cfg.n_agents_range is None else 1024
        self.replay = ReplayBuffer(self.cfg.buffer_capacity, self.model_cfg.n_obs, reserve=total,
                                   initial=initial, seeds=len(self.seeds))
        self.grad_steps = 0
        self.env_steps = 0
        self._envs: dict[tuple[int, int], SwarmEnv] = {}
        self.goal = torch.tensor(self.run.task.goal)

    # ------------------------------------------------------------------ helpers
    @property
    def num_seeds(self) -> int:
        """Seeds S trained by this job."""
        return len(self.seeds)

    def _env(self, n: int, num: int) -> SwarmEnv:
        key = (n, num)
        if key not in self._envs:
            self._envs[key] = ForceSwarmEnv(self.run.task.for_training(), n, num)
        return self._envs[key]

    def _neighbours(self, pos: Tensor) -> Tensor:
        """The training graph's neighbour lists (``model.train_graph``).

        Shapes:
            pos: (B, N, 2) -> (B, N, kk)
        """
        return training_neighbours(pos, self.model_cfg.k, self.model_cfg.train_graph)

    def _draw_n(self) -> int:
        if self.cfg.n_agents_range is None:
            return self.cfg.n_agents
        lo, hi = self.cfg.n_agents_range
        return int(torch.randint(lo, hi + 1, (1,), generator=self.streams[0].explore))

    def _validation_seeds(self) -> list[int]:
        return [self.cfg.validation_seed + v for v in range(self.cfg.validation_episodes)]

    def _explore(self, greedy: Tensor, eps: Tensor) -> Tensor:
        """Epsilon-greedy actions of every seed (each from its own generator); eps per episode.

        Shapes:
            greedy: (S, B, N) int64; eps: (B,) -> (S, B, N) int64
        """
        _, b, n = greedy.shape
        shape = (b, n) if self.cfg.exploration == "per_agent" else (b, 1)
        out = []
        for stream, g in zip(self.streams, greedy, strict=True):
            explore = torch.rand(shape, generator=stream.explore) < eps.unsqueeze(-1)
            random = torch.randint(self.model_cfg.n_actions, (b, n), generator=stream.explore)
            out.append(torch.where(explore.expand(b, n), random, g))
        return torch.stack(out)

    def _greedy(self, flat: Tensor, obs: Tensor, nbr: Tensor, where: str) -> Tensor:
        """Greedy actions of every seed's network ``flat``; raises on non-finite Q-values.

        Shapes:
            obs: (S, B, N, n_obs); nbr: (S, B, N, kk) -> (S, B, N)
        """
        q = self.learner.q_values(flat, obs, nbr)
        if not bool(torch.isfinite(q).all()):
            bad = int((~torch.isfinite(q)).flatten(1).any(1).nonzero()[0, 0])
            raise FloatingPointError(
                f"non-finite Q-values while acting ({where}, seed {self.seeds[bad]})")
        return q.argmax(dim=-1)

    # ------------------------------------------------------------------ learning
    def _target_q(self, next_obs: Tensor, next_nbr: Tensor) -> Tensor:
        """Q-values of the target networks on the next states of a run of sampled batches.

        One swarm size: one forward over all the rows (its shape is the same all run
        long). Several sizes (``train.n_agents_range``): one forward per batch of
        ``batch_size`` rows. ``sample_many`` splits a call's batches over the sizes
        at random, so a forward of all of a size's rows would meet a new shape for
        every (N, batches of that N) pair, up to ``updates_per_step * num_envs`` per
        N, and inductor compiles each one: a scale-aware job of the paper config
        compiled 67 such graphs in its first 620 episodes, 8-14 s each on a cold
        cache. Per batch, the target forward has one shape per N. The rows do not
        interact: the Q-values are bitwise the same either way
        (``tests/learn/test_train.py``).

        Shapes:
            next_obs: (S, R, N, n_obs); next_nbr: (S, R, N, kk) -> (S, R, N, n_actions),
            R a multiple of batch_size
        """
        target = self.learner.target
        if self.cfg.n_agents_range is None:
            return self.learner.q_values(target, next_obs, next_nbr)
        bs = self.cfg.batch_size
        return torch.cat([self.learner.q_values(target, next_obs[:, i:i + bs],
                                                next_nbr[:, i:i + bs])
                          for i in range(0, next_obs.shape[1], bs)], dim=1)

    def learn(self, count: int) -> list[Tensor]:
        """Take ``count`` gradient steps per seed (once the buffer holds ``learning_starts``).

        Returns:
            The detached loss of each step taken, each of shape (S,).
        """
        if count <= 0 or len(self.replay) < self.cfg.learning_starts:
            return []
        losses: list[Tensor] = []
        by_grad = self.cfg.target_update_unit == "grad_steps"
        # counted in env steps, the target is constant within one call (synced by collect)
        period = self.cfg.target_update if by_grad else None
        s_count = self.num_seeds
        replay_gens = [st.replay for st in self.streams]
        for batch in self.replay.sample_many(count, self.cfg.batch_size, replay_gens):
            c, _, bs, n = batch.actions.shape
            j = 0
            while j < c:
                seg = c - j if period is None else min(c - j, period - self.grad_steps % period)
                part = _slice(batch, j, j + seg)  # (seg, S, bs, ...)
                # target constant until the next sync: one forward for the whole segment
                # (several swarm sizes: one per batch, see _target_q)
                next_obs = part.next_obs.transpose(0, 1).reshape(s_count, seg * bs, n, -1)
                next_nbr = part.next_nbr.transpose(0, 1).reshape(s_count, seg * bs, n, -1)
                next_q = self._target_q(next_obs, next_nbr)
                y = td_target(part.rewards, next_q.view(s_count, seg, bs, n, -1).transpose(0, 1),
                              self.cfg.gamma)
                uniforms = self.learner.draw_uniforms(seg, bs, n,
                                                      [st.dropout for st in self.streams])
                for s in range(seg):
                    losses.append(self.learner.step(
                        part.obs[s], part.nbr[s], part.actions[s], y[s],
                        None if uniforms is None else [u[s] for u in uniforms]))
                self.grad_steps += seg
                if period is not None and self.grad_steps % period == 0:
                    self.learner.sync_target()
                j += seg
        return losses

    # ------------------------------------------------------------------ collection
    @torch.no_grad()
    def collect(
        self, n: int, episodes: list[int], validate: bool
    ) -> tuple[Tensor, list[Tensor], tuple[Tensor, Tensor] | None]:
        """Collect one batch of training episodes of every seed, learning after every step.

        Args:
            n: Swarm size.
            episodes: Episode indices collected together.
            validate: Also run the validation episodes with the frozen
                networks in the same VMAS batch.

        Returns:
            (collective return per seed and episode (S, B), losses (each (S,)),
            (val_return (S,), val_distance (S,)) or None)
        """
        cfg, s_count = self.cfg, self.num_seeds
        nb = len(episodes)
        val_seeds = self._validation_seeds() if validate else []
        nv = len(val_seeds)
        per = nb + nv
        env = self._env(n, s_count * per)
        seeds = [x for seed in self.seeds
                 for x in [train_episode_seed(seed, e) for e in episodes] + val_seeds]
        obs = env.reset(seeds).view(s_count, per, n, -1)
        nbr = self._neighbours(obs[..., :2].reshape(-1, n, 2)).view(s_count, per, n, -1)
        eps = torch.tensor([cfg.epsilon(e) for e in episodes])
        returns = torch.zeros(s_count, nb)
        val_ret = torch.zeros(s_count, nv)
        losses: list[Tensor] = []
        where = f"episodes {episodes[0]}..{episodes[-1]}"
        for t in range(self.run.task.max_steps):
            greedy = self._greedy(self.learner.online, obs[:, :nb], nbr[:, :nb],
                                  f"{where}, step {t}")
            actions = self._explore(greedy, eps)
            if nv:
                v_act = self._greedy(self.learner.frozen, obs[:, nb:], nbr[:, nb:],
                                     f"validation, step {t}")
                actions = torch.cat([actions, v_act], dim=1)
            next_obs, reward = env.step(actions.reshape(s_count * per, n))
            next_obs, reward = next_obs.view(s_count, per, n, -1), reward.view(s_count, per, n)
            next_nbr = self._neighbours(next_obs[..., :2].reshape(-1, n, 2)).view(
                s_count, per, n, -1)
            r_tr = reward[:, :nb]
            shared = self.run.task.reward == "shared"  # every agent learns the swarm's sum
            learn_r = r_tr.sum(-1, keepdim=True).expand(s_count, nb, n) if shared else r_tr
            self.replay.add(obs[:, :nb], actions[:, :nb], learn_r, next_obs[:, :nb],
                            nbr[:, :nb], next_nbr[:, :nb])
            before, self.env_steps = self.env_steps, self.env_steps + nb
            returns += r_tr.sum(-1)
            if nv:
                val_ret += reward[:, nb:].sum(-1)
            step_losses = self.learn(nb * cfg.updates_per_step)
            if step_losses:
                chunk = torch.stack(step_losses)  # (steps, S)
                finite = torch.isfinite(chunk)
                if not bool(finite.all()):
                    step, seed = (int(v) for v in (~finite).nonzero()[0])
                    raise FloatingPointError(
                        f"non-finite TD loss at gradient step {self.grad_steps - len(chunk) + step}"
                        f" of seed {self.seeds[seed]} ({where}, env step {t})"
                    )
                losses.append(chunk)
            period = cfg.target_update  # the authors' code: one global counter of env steps
            if cfg.target_update_unit == "env_steps" and (
                    self.env_steps // period > before // period):
                self.learner.sync_target()
            obs, nbr = next_obs, next_nbr
        val = None
        if nv:
            # positions, not the observation: a goal-centred obs_frame moves obs[..., :2]
            pos = env.positions().view(s_count, per, n, 2)
            dist = goal_distance(pos[:, nb:], self.goal).mean(dim=(1, 2))
            val = (val_ret.mean(dim=1), dist)
        return returns, losses, val

    @torch.no_grad()
    def validate_alone(self) -> tuple[Tensor, Tensor]:
        """Greedy validation of every seed's frozen network on its own VMAS batch.

        Returns:
            (mean collective return (S,), mean terminal goal distance (S,)) over
            the validation episodes.
        """
        n, s_count = self.cfg.n_agents, self.num_seeds
        seeds = self._validation_seeds()
        v = len(seeds)
        env = self._env(n, s_count * v)
        obs = env.reset(seeds * s_count).view(s_count, v, n, -1)
        ret = torch.zeros(s_count, v)
        for t in range(self.run.task.max_steps):
            nbr = self._neighbours(obs[..., :2].reshape(-1, n, 2)).view(s_count, v, n, -1)
            act = self._greedy(self.learner.frozen, obs, nbr, f"validation, step {t}")
            obs, reward = env.step(act.reshape(s_count * v, n))
            obs, reward = obs.view(s_count, v, n, -1), reward.view(s_count, v, n)
            ret += reward.sum(-1)
        dist = goal_distance(env.positions().view(s_count, v, n, 2), self.goal).mean(dim=(1, 2))
        return ret.mean(dim=1), dist

    # ------------------------------------------------------------------ the run
    def fit(self, progress: bool = False) -> list[TrainResult]:
        """Run all episodes of every seed; validate and keep each seed's best weights.

        Args:
            progress: Show a tqdm bar (else log each validation).

        Returns:
            One :class:`TrainResult` per seed, in the order of the runs.
        """
        results = [TrainResult() for _ in self.seeds]
        for _ in self.iterate(results, progress):
            pass
        return results

    def iterate(self, results: list[TrainResult], progress: bool = False) -> Iterator[int]:
        """:meth:`fit` one episode batch at a time, filling ``results`` (one per seed).

        Yields:
            The number of episodes done per seed after each collected batch
            (``swarmscale bench train`` interleaves trainers this way).
        """
        cfg = self.cfg
        idents = [r.identity() for r in self.runs]
        start = time.perf_counter()
        pending: int | None = None  # episode whose weights are frozen, not yet validated
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=cfg.episodes, unit="ep", file=sys.stderr)

        def record_validation(episode: int, val: tuple[Tensor, Tensor]) -> None:
            for i, result in enumerate(results):
                ret, dist = float(val[0][i]), float(val[1][i])
                result.validations.append({"episode": episode, "val_return": ret,
                                           "val_distance": dist})
                for row in result.rows:
                    if row["episode"] == episode:
                        row["val_return"] = ret
                if ret > result.best_val:
                    result.best_val, result.best_episode = ret, episode
                    result.best_state = self.learner.state_dict(self.learner.frozen, i)
            best = " ".join(f"{r.best_val:.1f}@{r.best_episode}" for r in results)
            msg = (f"validation after episode {episode}: returns "
                   f"{' '.join(f'{float(x):.1f}' for x in val[0])} (best per seed {best})")
            if bar is not None:
                bar.set_postfix_str(f"val {float(val[0].mean()):.0f}")
            else:
                log.info(msg)

        episode = 0
        while episode < cfg.episodes:
            nb = min(cfg.num_envs, cfg.episodes - episode)
            n = self._draw_n()
            episodes = list(range(episode, episode + nb))
            piggyback = pending is not None and n == cfg.n_agents
            if pending is not None and not piggyback:
                record_validation(pending, self.validate_alone())
                pending = None
            returns, losses, val = self.collect(n, episodes, validate=piggyback)
            if piggyback:
                assert val is not None and pending is not None
                record_validation(pending, val)
                pending = None
            loss = torch.cat(losses).mean(dim=0) if losses else torch.full(
                (self.num_seeds,), math.nan)
            wall = time.perf_counter() - start
            for i, result in enumerate(results):
                for j, e in enumerate(episodes):
                    result.rows.append({
                        **idents[i], "episode": e, "collective_return": float(returns[i, j]),
                        "td_loss": float(loss[i]), "epsilon": cfg.epsilon(e),
                        "env_steps": (e + 1) * self.run.task.max_steps,
                        "grad_steps": self.grad_steps, "wall_seconds": wall,
                        "val_return": math.nan,
                    })
            episode += nb
            if bar is not None:
                bar.update(nb)
            if episode // cfg.validate_every > (episode - nb) // cfg.validate_every or (
                episode == cfg.episodes
            ):
                self.learner.freeze()
                pending = episode - 1
            if episode < cfg.episodes:
                yield episode
        if pending is not None:
            record_validation(pending, self.validate_alone())
        for i, result in enumerate(results):
            result.final_state = self.learner.state_dict(self.learner.online, i)
        if bar is not None:
            bar.close()
        yield episode


def _slice(batch: ReplayBatch, a: int, b: int) -> ReplayBatch:
    return ReplayBatch(batch.obs[a:b], batch.actions[a:b], batch.rewards[a:b],
                       batch.next_obs[a:b], batch.nbr[a:b], batch.next_nbr[a:b])


def train_seeds(
    runs: Sequence[RunConfig], policy_paths: Sequence[str | Path],
    curve_paths: Sequence[str | Path], threads: int = 1, progress: bool | None = None,
) -> list[dict[str, Any]]:
    """Train the seeds of one (task, variant) together; write each seed's two files.

    Scale-aware runs (``n_agents_range``) are trained one seed after the
    other (their N draws cannot share a VMAS batch); every other variant as
    one :class:`Trainer` of all seeds.

    Args:
        runs: The resolved configs, one per seed, equal but for the seed.
        policy_paths: Destination of each seed's best checkpoint.
        curve_paths: Destination of each seed's per-episode learning curve.
        threads: torch intra-op threads (the rule's ``threads``).
        progress: tqdm bar; default: only when stderr is a TTY.

    Returns:
        One summary per seed: best_episode, val_return, episodes, env_steps,
        grad_steps, wall_seconds, validations (episode, val_return, val_distance).

    Raises:
        ValueError: Runs that cannot train together, or path lists of another length.
        FloatingPointError: On a non-finite TD loss or Q-value (names where and the seed).
    """
    runs = list(runs)
    if not (len(runs) == len(policy_paths) == len(curve_paths)):
        raise ValueError(f"paths: {len(runs)} runs need as many policy and curve paths, got "
                         f"{len(policy_paths)} and {len(curve_paths)}")
    _check_stackable(runs[:1] if runs else runs)
    for run in runs:
        train_episode_seed(run.seed, run.train.episodes - 1)  # impossible seed range: fail now
    if runs[0].train.n_agents_range is not None and len(runs) > 1:
        return [summary for i in range(len(runs)) for summary in train_seeds(
            runs[i:i + 1], policy_paths[i:i + 1], curve_paths[i:i + 1], threads, progress)]
    _check_stackable(runs)
    torch.set_num_threads(int(threads))
    if progress is None:
        progress = sys.stderr.isatty()
    run = runs[0]
    log.info("training %s/%s seeds %s (%s), config %s", run.task.name, run.variant,
             [r.seed for r in runs], run.model.aggregator, run.hash)
    start = time.perf_counter()
    trainer = Trainer(runs)
    results = trainer.fit(progress=progress)
    wall = time.perf_counter() - start
    summaries = []
    for r, result, policy_path, curve_path in zip(runs, results, policy_paths, curve_paths,
                                                   strict=True):
        final = r.train.checkpoint == "final"  # the authors' code kept the last weights
        state = result.final_state if final else result.best_state
        assert state is not None
        saved = GraphQNetwork(r.model)
        saved.load_state_dict(state)
        extra = {"validations": result.validations, "wall_seconds": wall,
                 "grad_steps": trainer.grad_steps, "env_steps": trainer.env_steps,
                 "seeds_in_job": trainer.seeds, "checkpoint": r.train.checkpoint}
        episode, val = (r.train.episodes - 1, result.validations[-1]["val_return"]) if final else (
            result.best_episode, result.best_val)
        save_policy(policy_path, saved, r, episode, val, extra=extra)
        write_table(pd.DataFrame(result.rows), curve_path, TRAIN_SCHEMA, provenance(r.to_dict()))
        summaries.append({
            "best_episode": result.best_episode, "val_return": result.best_val,
            "episodes": r.train.episodes, "env_steps": trainer.env_steps,
            "grad_steps": trainer.grad_steps, "wall_seconds": wall,
            "validations": result.validations,
        })
        log.info("seed %d: best validation return %.1f after episode %d", r.seed,
                 result.best_val, result.best_episode)
    log.info("done in %.1f s", wall)
    return summaries


def train(
    run: RunConfig, policy_path: str | Path, curve_path: str | Path, threads: int = 1,
    progress: bool | None = None,
) -> dict[str, Any]:
    """Train one DGQL policy and write ``policy.pt`` (best by validation) and ``curve.parquet``.

    A one-seed :func:`train_seeds`; the seed's numbers are the same as inside
    a job of several seeds.

    Returns:
        The summary of :func:`train_seeds`.
    """
    return train_seeds([run], [policy_path], [curve_path], threads, progress)[0]
