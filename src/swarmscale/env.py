"""A thin tensor interface over a VMAS environment of one swarm task.

VMAS speaks lists (one tensor per agent); the learner speaks ``(B, N, ...)``
tensors. :class:`SwarmEnv` converts between the two and owns episode seeding,
so the training loop, validation, evaluation and baselines all see the same
start states for the same seeds.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import vmas
from torch import Tensor

from swarmscale.config import TaskConfig
from swarmscale.tasks import SwarmScenario


class SwarmEnv:
    """``num_envs`` parallel episodes of one task with ``n_agents`` agents.

    Args:
        task: The task's geometry, reward and physics.
        n_agents: Swarm size N.
        num_envs: Parallel episodes B (VMAS batch dimension).
        device: Torch device of the simulation.
    """

    def __init__(self, task: TaskConfig, n_agents: int, num_envs: int, device: str = "cpu"):
        if n_agents < 2:
            raise ValueError(f"n_agents: a swarm needs at least 2 agents, got {n_agents}")
        if num_envs < 1:
            raise ValueError(f"num_envs: must be >= 1, got {num_envs}")
        self.task = task
        self.n_agents = n_agents
        self.num_envs = num_envs
        self.scenario = SwarmScenario()
        self.env = vmas.make_env(
            scenario=self.scenario,
            num_envs=num_envs,
            device=device,
            continuous_actions=False,
            max_steps=None,
            seed=None,
            task=task,
            n_agents=n_agents,
        )
        self.t = 0

    def reset(self, episode_seeds: Sequence[int]) -> Tensor:
        """Start one episode per environment from its seed.

        Shapes:
            output: obs (B, N, 6)
        """
        if len(episode_seeds) != self.num_envs:
            raise ValueError(f"episode_seeds: need {self.num_envs} seeds, got {len(episode_seeds)}")
        self.scenario.episode_seeds = [int(s) for s in episode_seeds]
        obs = self.env.reset()
        self.t = 0
        return torch.stack(obs, dim=1)

    def step(self, actions: Tensor) -> tuple[Tensor, Tensor]:
        """Apply one discrete action per agent.

        Shapes:
            actions: (B, N) int64 in [0, 9) -> obs (B, N, 6), reward (B, N)
        """
        obs, rew, _, _ = self.env.step(list(actions.unbind(dim=1)))
        self.t += 1
        return torch.stack(obs, dim=1), torch.stack(rew, dim=1)

    def positions(self) -> Tensor:
        """Current agent positions, shape (B, N, 2)."""
        return self.scenario.positions()

    @property
    def done(self) -> bool:
        """Whether the episode batch has reached ``max_steps``."""
        return self.t >= self.task.max_steps
