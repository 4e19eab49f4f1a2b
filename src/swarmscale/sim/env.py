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
from swarmscale.sim.tasks import ACTION_FORCES, SwarmScenario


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

    def reset(self, episode_seeds: Sequence[int] | None = None,
              centres: Tensor | None = None) -> Tensor:
        """Start one episode per environment from its seed, or around a given start centre.

        Args:
            episode_seeds: One start-state seed per environment (the centre is drawn from it).
            centres: Or one swarm centre per environment (the grid is laid around it).

        Shapes:
            centres: (B, 2) float32 -> obs (B, N, n_obs)

        Raises:
            ValueError: Unless exactly one of the two is given, one per environment.
        """
        if (episode_seeds is None) == (centres is None):
            raise ValueError("reset: give episode_seeds or centres (one of the two)")
        starts = episode_seeds if centres is None else centres
        if len(starts) != self.num_envs:
            what = "episode_seeds" if centres is None else "centres"
            raise ValueError(f"{what}: need {self.num_envs}, got {len(starts)}")
        if centres is None:
            self.scenario.episode_seeds = [int(s) for s in episode_seeds]
            self.scenario.episode_centres = None
        else:
            if tuple(centres.shape) != (self.num_envs, 2):
                raise ValueError(f"centres: expected shape ({self.num_envs}, 2), got "
                                 f"{tuple(centres.shape)}")
            self.scenario.episode_seeds = None
            self.scenario.episode_centres = centres.to(torch.float32)
        obs = self.env.reset()
        return torch.stack(obs, dim=1)

    def step(self, actions: Tensor) -> tuple[Tensor, Tensor]:
        """Apply one discrete action per agent.

        Shapes:
            actions: (B, N) int64 in [0, 9) -> obs (B, N, 6), reward (B, N)
        """
        obs, rew, _, _ = self.env.step(list(actions.unbind(dim=1)))
        return torch.stack(obs, dim=1), torch.stack(rew, dim=1)

    def positions(self) -> Tensor:
        """Current agent positions, shape (B, N, 2)."""
        return self.scenario.positions()



class ForceSwarmEnv(SwarmEnv):
    """:class:`SwarmEnv` that steps the VMAS world with the actions' forces directly.

    ``vmas.Environment.step`` spends most of a step on wrapper work done per
    agent in Python: converting each discrete index to a force (a dozen
    small ops), cloning and checking each action, swapping VMAS's private RNG
    state in and out, and asking the scenario for each agent's observation
    and reward. This environment maps all indices through
    :data:`swarmscale.sim.tasks.ACTION_FORCES` in one gather, hands each agent its
    force, advances VMAS's own ``World`` (the physics: forces, collisions,
    integration) exactly as ``Environment.step`` does, and reads observations
    and rewards for the whole swarm at once from the scenario. Trajectories,
    observations and rewards are bit-identical to the VMAS environment's
    (``tests/learn/test_train.py`` checks both tasks), and a step is cheaper
    because the per-agent wrapper work is gone.
    Nothing in these scenarios draws random numbers while stepping, so
    skipping VMAS's RNG swap changes no stream.
    """

    def __init__(self, task: TaskConfig, n_agents: int, num_envs: int, device: str = "cpu"):
        if n_agents < 2:
            raise ValueError(f"n_agents: a swarm needs at least 2 agents, got {n_agents}")
        self.task, self.n_agents, self.num_envs = task, n_agents, num_envs
        self.scenario = SwarmScenario()
        self.env = vmas.make_env(
            scenario=self.scenario, num_envs=num_envs, device=device, continuous_actions=True,
            max_steps=None, seed=None, task=task, n_agents=n_agents,
        )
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
        return scenario.swarm_observation(), scenario.swarm_reward()
