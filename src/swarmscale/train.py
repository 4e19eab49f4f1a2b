"""DGQL training (Algorithm 1) at the paper's settings (Table 2).

The loop, as the algorithm reads::

    seed everything (one place: _seed_everything)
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
  Q-values, which ``tests/test_execute.py`` shows equal to the decentralised
  execution of Algorithm 2.
* **Seeds**: episode ``e`` of training seed ``s`` starts from
  :func:`train_episode_seed` ``= 10_000_000 + 100_000 s + e``, disjoint from
  the validation (900_000 + v) and evaluation (1_000_000 + ...) seeds.
* Dropout is active in the online network's loss only; acting, validation and
  the target use eval mode.

Speed (issue 3): the learning step uses :mod:`swarmscale.dense` (gathers over
stored neighbour indices instead of PyG scatters), the replay stores the
graphs as neighbour indices, the target values of all gradient steps of one
collected step are computed in one batched forward (the target network is
constant between syncs), and Adam runs on one flat parameter tensor. For GAT
networks the whole gradient step is one function
(:class:`swarmscale.optim.FusedGATUpdate`), compiled by inductor with
``train.compile`` together with the target and acting forwards; VMAS's world
is stepped without the per-agent wrapper work (:class:`ForceSwarmEnv`).
"""

from __future__ import annotations

import copy
import logging
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
import torch.nn.functional as F
from torch import Tensor

from swarmscale.checkpoint import save_policy
from swarmscale.config import SEEDS_PER_RUN, TRAIN_SEED_BASE, RunConfig
from swarmscale.dense import GATTDStep, dense_q
from swarmscale.env import SwarmEnv
from swarmscale.graph import knn_neighbours, neighbours_to_edge_index
from swarmscale.io import provenance, write_parquet
from swarmscale.model import GraphQNetwork
from swarmscale.optim import FlatAdam, FusedGATUpdate, flatten_parameters
from swarmscale.replay import ReplayBatch, ReplayBuffer
from swarmscale.tasks import ACTION_FORCES, SwarmScenario, goal_distance

log = logging.getLogger(__name__)


CURVE_COLUMNS = (
    "task", "variant", "seed", "k", "layers", "aggregator", "n_train", "episode",
    "collective_return", "td_loss", "epsilon", "env_steps", "grad_steps", "wall_seconds",
    "val_return",
)
"""Columns of ``curve.parquet`` (defined in :data:`swarmscale.columns.TRAIN_SCHEMA`)."""


class ForceSwarmEnv(SwarmEnv):
    """:class:`SwarmEnv` that steps the VMAS world with the actions' forces directly.

    ``vmas.Environment.step`` spends most of a step on wrapper work done per
    agent in Python: converting each discrete index to a force (a dozen
    small ops), cloning and checking each action, swapping VMAS's private RNG
    state in and out, and asking the scenario for each agent's observation
    and reward. This environment maps all indices through
    :data:`swarmscale.tasks.ACTION_FORCES` in one gather, hands each agent its
    force, advances VMAS's own ``World`` (the physics: forces, collisions,
    integration) exactly as ``Environment.step`` does, and reads observations
    and rewards for the whole swarm at once from the scenario. Trajectories,
    observations and rewards are bit-identical to the VMAS environment's
    (``tests/test_train.py`` checks both tasks); a step costs about half.
    Nothing in these scenarios draws random numbers while stepping, so
    skipping VMAS's RNG swap changes no stream.
    """

    def __init__(self, task, n_agents: int, num_envs: int, device: str = "cpu"):
        import vmas

        if n_agents < 2:
            raise ValueError(f"n_agents: a swarm needs at least 2 agents, got {n_agents}")
        self.task, self.n_agents, self.num_envs = task, n_agents, num_envs
        self.scenario = SwarmScenario()
        self.env = vmas.make_env(
            scenario=self.scenario, num_envs=num_envs, device=device, continuous_actions=True,
            max_steps=None, seed=None, task=task, n_agents=n_agents,
        )
        self.t = 0
        self._forces = ACTION_FORCES.to(device) * task.u_range
        self._agents = list(self.env.world.agents)
        if any(a.u_noise or a.action_script is not None for a in self._agents):
            raise ValueError("ForceSwarmEnv: agents with action noise or scripts are not supported")

    def step(self, actions: Tensor) -> tuple[Tensor, Tensor]:
        """Apply one discrete action per agent (as :meth:`SwarmEnv.step`).

        Shapes:
            actions: (B, N) int64 in [0, 9) -> obs (B, N, 6), reward (B, N)
        """
        forces = self._forces[actions.t()]  # (N, B, 2): one contiguous force block per agent
        env, scenario = self.env, self.scenario
        for agent, force in zip(self._agents, forces, strict=True):
            agent.action.u = force
            scenario.env_process_action(agent)  # the agent's dynamics turn u into its force
        scenario.pre_step()
        env.world.step()
        scenario.post_step()
        env.steps += 1
        self.t += 1
        return scenario.swarm_observation(), scenario.swarm_reward()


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


def td_loss(q: Tensor, actions: Tensor, target: Tensor) -> Tensor:
    """Mean over batch and agents of ``(Q_i[a_i] - y_i)^2``.

    Shapes:
        q: (batch, N, n_actions); actions: (batch, N) int64; target: (batch, N) -> ()
    """
    q_a = q.gather(-1, actions.unsqueeze(-1)).squeeze(-1)
    return F.mse_loss(q_a, target)


def _seed_everything(seed: int) -> tuple[torch.Generator, torch.Generator]:
    """The one place where training randomness is seeded.

    ``torch.manual_seed`` drives network initialisation and dropout; the
    exploration generator drives epsilon draws, random actions and swarm-size
    draws; the replay generator drives minibatch sampling. Start states come
    from per-episode seeds (:func:`train_episode_seed`).
    """
    torch.manual_seed(seed)
    explore = torch.Generator().manual_seed(2 * seed + 1)
    replay = torch.Generator().manual_seed(2 * seed + 2)
    return explore, replay


@dataclass
class TrainResult:
    """What a training run returns besides its files."""

    rows: list[dict[str, Any]] = field(default_factory=list)
    best_state: dict[str, Tensor] | None = None
    best_episode: int = -1
    best_val: float = -math.inf
    validations: list[dict[str, float]] = field(default_factory=list)


class Trainer:
    """DGQL learner and collector for one :class:`RunConfig`.

    Args:
        run: The resolved job config.
    """

    def __init__(self, run: RunConfig):
        self.run = run
        self.cfg = run.train
        self.mcfg = run.model
        self.explore_gen, self.replay_gen = _seed_everything(run.seed)
        self.online = GraphQNetwork(self.mcfg)
        self.target = copy.deepcopy(self.online).eval()
        for p in self.target.parameters():
            p.requires_grad_(False)
        self.val_net = copy.deepcopy(self.target)
        self.flat = flatten_parameters(self.online)
        # target and validation weights as flat vectors too (the fused forwards read them)
        self._flats = {id(net): flatten_parameters(net) for net in (self.target, self.val_net)}
        self._flats[id(self.online)] = self.flat
        self.optimizer = FlatAdam(self.flat, lr=self.cfg.lr)
        total = self.cfg.episodes * run.task.max_steps
        self.replay = ReplayBuffer(self.cfg.buffer_capacity, self.mcfg.n_obs, reserve=total)
        self._online_modules = list(self.online.modules())
        self.q_fn = dense_q if self.cfg.backend == "dense" else _pyg_q
        self.fused = None
        if self.cfg.backend == "dense" and GATTDStep.supports(self.online):
            # loss, hand-derived gradients, clipping and Adam in one function; compiled on demand
            self.fused = FusedGATUpdate(self.online, self.flat, self.optimizer,
                                        grad_clip=self.cfg.grad_clip, compile=self.cfg.compile)
            if self.cfg.compile:
                self.q_fn = self._fused_q
        elif self.cfg.compile:
            log.info("train.compile applies to the GAT fast path; %s/%s runs eager",
                     self.mcfg.aggregator, self.cfg.backend)
        self.grad_steps = 0
        self.env_steps = 0
        self._envs: dict[tuple[int, int], SwarmEnv] = {}
        self.goal = torch.tensor(run.task.goal)

    # ------------------------------------------------------------------ helpers
    def _env(self, n: int, num: int) -> SwarmEnv:
        key = (n, num)
        if key not in self._envs:
            self._envs[key] = ForceSwarmEnv(self.run.task.for_training(), n, num)
        return self._envs[key]

    def _draw_n(self) -> int:
        if self.cfg.n_agents_range is None:
            return self.cfg.n_agents
        lo, hi = self.cfg.n_agents_range
        return int(torch.randint(lo, hi + 1, (1,), generator=self.explore_gen))

    def _validation_seeds(self) -> list[int]:
        return [self.cfg.validation_seed + v for v in range(self.cfg.validation_episodes)]

    def _explore(self, greedy: Tensor, eps: Tensor) -> Tensor:
        """Epsilon-greedy actions; eps is per environment.

        Shapes:
            greedy: (B, N) int64; eps: (B,) -> (B, N) int64
        """
        b, n = greedy.shape
        shape = (b, n) if self.cfg.exploration == "per_agent" else (b, 1)
        explore = torch.rand(shape, generator=self.explore_gen) < eps.unsqueeze(-1)
        random = torch.randint(self.mcfg.n_actions, (b, n), generator=self.explore_gen)
        return torch.where(explore.expand(b, n), random, greedy)

    def _online_mode(self, training: bool) -> None:
        """``online.train(training)`` without the recursive call (it runs every env step)."""
        for module in self._online_modules:
            module.training = training

    def _fused_q(self, net: GraphQNetwork, obs: Tensor, nbr: Tensor) -> Tensor:
        """Q-values through the compiled fused forward, from ``net``'s flat weights."""
        assert self.fused is not None
        return self.fused.q_values(self._flats[id(net)].data, obs, nbr)

    def _sync_target(self) -> None:
        self.target.load_state_dict(self.online.state_dict())

    # ------------------------------------------------------------------ learning
    def _gradient_step(
        self, batch_obs: Tensor, nbr: Tensor, actions: Tensor, y: Tensor,
        uniforms: list[Tensor] | None = None,
    ) -> Tensor:
        if self.fused is not None:  # hand-derived gradients, equal to autograd's (tested)
            return self.fused(batch_obs, nbr, actions, y, uniforms)
        q = self.q_fn(self.online, batch_obs, nbr)
        loss = td_loss(q, actions, y)
        self.flat.grad.zero_()
        loss.backward()
        if self.cfg.grad_clip is not None:
            torch.nn.utils.clip_grad_norm_([self.flat], self.cfg.grad_clip)
        self.optimizer.step()
        return loss.detach()

    def learn(self, count: int) -> list[Tensor]:
        """Take ``count`` gradient steps (once the buffer holds ``learning_starts``).

        Returns:
            The detached loss of each step taken.
        """
        if count <= 0 or len(self.replay) < self.cfg.learning_starts:
            return []
        losses: list[Tensor] = []
        self._online_mode(True)
        period = self.cfg.target_update
        for batch in self.replay.sample_many(count, self.cfg.batch_size, self.replay_gen):
            c = batch.obs.shape[0]
            j = 0
            while j < c:
                seg = min(c - j, period - self.grad_steps % period)
                part = _slice(batch, j, j + seg)
                with torch.no_grad():  # target constant until the next sync
                    n = part.n_agents
                    next_q = self.q_fn(
                        self.target, part.next_obs.reshape(-1, n, self.mcfg.n_obs),
                        part.next_nbr.reshape(-1, n, part.next_nbr.shape[-1]),
                    )
                    y = td_target(part.rewards, next_q.view(*part.rewards.shape, -1),
                                  self.cfg.gamma)
                uniforms = None
                if self.fused is not None:  # dropout draws of the whole segment at once
                    uniforms = self.fused.block_uniforms(seg, *part.obs.shape[1:3])
                for s in range(seg):
                    losses.append(self._gradient_step(
                        part.obs[s], part.nbr[s], part.actions[s], y[s],
                        None if uniforms is None else [u[s] for u in uniforms]))
                self.grad_steps += seg
                if self.grad_steps % period == 0:
                    self._sync_target()
                j += seg
        return losses

    # ------------------------------------------------------------------ collection
    @torch.no_grad()
    def _greedy(self, net: GraphQNetwork, obs: Tensor, nbr: Tensor, where: str) -> Tensor:
        q = self.q_fn(net, obs, nbr)
        if not bool(torch.isfinite(q).all()):
            raise FloatingPointError(f"non-finite Q-values while acting ({where})")
        return q.argmax(dim=-1)

    def collect(
        self, n: int, episodes: list[int], validate: bool
    ) -> tuple[Tensor, list[Tensor], tuple[float, float] | None]:
        """Collect one batch of training episodes, learning after every step.

        Args:
            n: Swarm size.
            episodes: Episode indices collected together.
            validate: Also run the validation episodes with the frozen
                ``val_net`` in the same VMAS batch.

        Returns:
            (collective return per episode (B,), losses, (val_return, val_distance) or None)
        """
        cfg, k = self.cfg, self.mcfg.k
        nb = len(episodes)
        val_seeds = self._validation_seeds() if validate else []
        nv = len(val_seeds)
        env = self._env(n, nb + nv)
        seeds = [train_episode_seed(self.run.seed, e) for e in episodes] + val_seeds
        obs = env.reset(seeds)
        nbr = knn_neighbours(obs[..., :2], k)
        eps = torch.tensor([cfg.epsilon(e) for e in episodes])
        returns = torch.zeros(nb)
        val_ret = torch.zeros(nv)
        losses: list[Tensor] = []
        where = f"episodes {episodes[0]}..{episodes[-1]}"
        self._online_mode(False)
        for t in range(self.run.task.max_steps):
            greedy = self._greedy(self.online, obs[:nb], nbr[:nb], f"{where}, step {t}")
            actions = self._explore(greedy, eps)
            if nv:
                v_act = self._greedy(self.val_net, obs[nb:], nbr[nb:], f"validation, step {t}")
                actions = torch.cat([actions, v_act])
            next_obs, reward = env.step(actions)
            next_nbr = knn_neighbours(next_obs[..., :2], k)
            r_tr = reward[:nb]
            shared = self.run.task.reward == "shared"  # every agent learns the swarm's sum
            learn_r = r_tr.sum(-1, keepdim=True).expand(nb, n) if shared else r_tr
            self.replay.add(obs[:nb], actions[:nb], learn_r, next_obs[:nb], nbr[:nb],
                            next_nbr[:nb])
            self.env_steps += nb
            returns += r_tr.sum(-1)
            if nv:
                val_ret += reward[nb:].sum(-1)
            step_losses = self.learn(nb * cfg.updates_per_step)
            if step_losses:
                chunk = torch.stack(step_losses)
                if not bool(torch.isfinite(chunk).all()):
                    bad = int((~torch.isfinite(chunk)).nonzero()[0, 0])
                    raise FloatingPointError(
                        f"non-finite TD loss at gradient step {self.grad_steps - len(chunk) + bad}"
                        f" ({where}, env step {t})"
                    )
                losses.append(chunk)
                self._online_mode(False)
            obs, nbr = next_obs, next_nbr
        val = None
        if nv:
            dist = goal_distance(env.positions()[nb:], self.goal).mean()
            val = (float(val_ret.mean()), float(dist))
        return returns, losses, val

    @torch.no_grad()
    def validate_alone(self) -> tuple[float, float]:
        """Greedy validation of ``val_net`` on its own VMAS batch.

        Returns:
            (mean collective return, mean terminal goal distance) over the validation episodes.
        """
        n = self.cfg.n_agents
        seeds = self._validation_seeds()
        env = self._env(n, len(seeds))
        obs = env.reset(seeds)
        ret = torch.zeros(len(seeds))
        for t in range(self.run.task.max_steps):
            nbr = knn_neighbours(obs[..., :2], self.mcfg.k)
            obs, reward = env.step(self._greedy(self.val_net, obs, nbr, f"validation, step {t}"))
            ret += reward.sum(-1)
        dist = goal_distance(env.positions(), self.goal).mean()
        return float(ret.mean()), float(dist)

    # ------------------------------------------------------------------ the run
    def fit(self, progress: bool = False) -> TrainResult:
        """Run all episodes; validate and keep the best weights.

        Args:
            progress: Show a tqdm bar (else log each validation).
        """
        cfg = self.cfg
        result = TrainResult()
        ident = _identity(self.run)
        start = time.perf_counter()
        pending: int | None = None  # episode whose weights val_net holds, not yet validated
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=cfg.episodes, unit="ep", file=sys.stderr)

        def record_validation(episode: int, val: tuple[float, float]) -> None:
            ret, dist = val
            result.validations.append({"episode": episode, "val_return": ret,
                                       "val_distance": dist})
            for row in result.rows:
                if row["episode"] == episode:
                    row["val_return"] = ret
            if ret > result.best_val:
                result.best_val, result.best_episode = ret, episode
                result.best_state = {k: v.clone() for k, v in self.val_net.state_dict().items()}
            msg = (f"validation after episode {episode}: return {ret:.1f}, terminal distance "
                   f"{dist:.3f} m (best {result.best_val:.1f} @ {result.best_episode})")
            if bar is not None:
                bar.set_postfix_str(f"val {ret:.0f} d {dist:.2f}")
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
            loss = float(torch.cat(losses).mean()) if losses else math.nan
            wall = time.perf_counter() - start
            for j, e in enumerate(episodes):
                result.rows.append({
                    **ident, "episode": e, "collective_return": float(returns[j]),
                    "td_loss": loss, "epsilon": cfg.epsilon(e),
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
                self.val_net.load_state_dict(self.online.state_dict())
                pending = episode - 1
        if pending is not None:
            record_validation(pending, self.validate_alone())
        if bar is not None:
            bar.close()
        return result


def _slice(batch: ReplayBatch, a: int, b: int) -> ReplayBatch:
    return ReplayBatch(batch.obs[a:b], batch.actions[a:b], batch.rewards[a:b],
                       batch.next_obs[a:b], batch.nbr[a:b], batch.next_nbr[a:b])


def _pyg_q(model: GraphQNetwork, obs: Tensor, nbr: Tensor) -> Tensor:
    """Q-values through the PyG layers (backend ``pyg``).

    Shapes:
        obs: (B, N, n_obs); nbr: (B, N, kk) -> (B, N, n_actions)
    """
    b, n, d = obs.shape
    return model(obs.reshape(b * n, d), neighbours_to_edge_index(nbr)).view(b, n, -1)


def _identity(run: RunConfig) -> dict[str, Any]:
    return {
        "task": run.task.name, "variant": run.variant, "seed": int(run.seed),
        "k": int(run.model.k), "layers": int(run.model.layers),
        "aggregator": run.model.aggregator, "n_train": int(run.train.n_agents),
    }


def curve_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """The ``curve.parquet`` rows with the schema's column order and dtypes."""
    df = pd.DataFrame(rows, columns=list(CURVE_COLUMNS))
    for col in ("seed", "k", "layers", "n_train", "episode", "env_steps", "grad_steps"):
        df[col] = df[col].astype(np.int64)
    for col in ("collective_return", "td_loss", "epsilon", "wall_seconds", "val_return"):
        df[col] = df[col].astype(np.float64)
    for col in ("task", "variant", "aggregator"):
        df[col] = df[col].astype(object)
    return df


def train(
    run: RunConfig, policy_path: str | Path, curve_path: str | Path, threads: int = 1,
    progress: bool | None = None,
) -> dict[str, Any]:
    """Train one DGQL policy and write ``policy.pt`` (best by validation) and ``curve.parquet``.

    Args:
        run: The resolved (task, variant, seed) config.
        policy_path: Destination of the best checkpoint.
        curve_path: Destination of the per-episode learning curve.
        threads: torch intra-op threads (the rule's ``threads``).
        progress: tqdm bar; default: only when stderr is a TTY.

    Returns:
        A summary: best_episode, val_return, episodes, env_steps, grad_steps,
        wall_seconds, validations (episode, val_return, val_distance).

    Raises:
        FloatingPointError: On a non-finite TD loss or Q-value (names where).
    """
    torch.set_num_threads(int(threads))
    if progress is None:
        progress = sys.stderr.isatty()
    seeds_needed = run.train.episodes
    train_episode_seed(run.seed, seeds_needed - 1)  # fail early on an impossible seed range
    log.info("training %s/%s seed %d (%s), config %s", run.task.name, run.variant, run.seed,
             run.model.aggregator, run.hash)
    start = time.perf_counter()
    trainer = Trainer(run)
    result = trainer.fit(progress=progress)
    wall = time.perf_counter() - start
    assert result.best_state is not None
    best = GraphQNetwork(run.model)
    best.load_state_dict(result.best_state)
    summary = {
        "best_episode": result.best_episode, "val_return": result.best_val,
        "episodes": run.train.episodes, "env_steps": trainer.env_steps,
        "grad_steps": trainer.grad_steps, "wall_seconds": wall,
        "validations": result.validations,
    }
    save_policy(policy_path, best, run, result.best_episode, result.best_val,
                extra={"validations": result.validations, "wall_seconds": wall,
                       "grad_steps": trainer.grad_steps, "env_steps": trainer.env_steps})
    write_parquet(curve_frame(result.rows), curve_path, provenance(run.to_dict()))
    log.info("done in %.1f s: best validation return %.1f after episode %d", wall,
             result.best_val, result.best_episode)
    return summary
