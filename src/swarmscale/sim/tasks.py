"""The paper's two swarm tasks as VMAS scenarios (Section 5.1).

* **Go-to-Position**: every agent is rewarded ``r_i = -||p_i - g||`` (Eq. 16).
* **Obstacle Avoidance**: the same plus a penalty near a solid circular obstacle,
  ``r_i = -||p_i - g|| - alpha * max(0, d_thresh - ||p_i - o||)`` (Eq. 17).

Both are vectorised over ``num_envs`` (VMAS's batch dimension), take the swarm
size ``n_agents`` and a :class:`~swarmscale.config.TaskConfig`, observe
``[x, y, vx, vy, gx, gy]`` per agent and act with VMAS's native discrete
actions over ``nvec = [3, 3]``: flat action ``a`` is the force
``(f(a // 3), f(a % 3)) * u_range`` with ``f(0) = 0, f(1) = -1, f(2) = +1``.

Start states are drawn from a per-environment :class:`torch.Generator` seeded
by :attr:`SwarmScenario.episode_seeds`, never from the global RNG, so episode
``e`` starts from the same state for every policy that is given the same seed;
or the start centres are given (:attr:`SwarmScenario.episode_centres`: the
authors' test starts, ``evaluate.starts: authors``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor
from vmas.simulator.core import Agent, Landmark, Sphere, World
from vmas.simulator.scenario import BaseScenario
from vmas.simulator.utils import Color

from swarmscale.config import TaskConfig

_F = (0.0, -1.0, 1.0)
ACTION_FORCES = torch.tensor([[_F[a // 3], _F[a % 3]] for a in range(9)], dtype=torch.float32)
"""Force direction of each of the 9 discrete actions, shape (9, 2) (times ``u_range``)."""


def grid_offsets(n_agents: int, spacing: float, precision: str = "float32") -> Tensor:
    """Offsets of a square start grid centred on the origin, as float32.

    ``ceil(sqrt(N))`` columns, filled row by row, centred on the grid's own
    bounding box: agent ``i`` sits at ``((i % cols - (cols - 1) / 2) * spacing,
    (i // cols - (rows - 1) / 2) * spacing)``. ``precision`` is where that
    product is computed (``env.grid_offsets``): ``float32``, or ``float64``
    and then rounded to float32, which is what the authors' code does (it adds
    a Python float to a float32 centre, and torch rounds the float to float32
    before the float32 addition; ``tests/sim/test_tasks.py`` checks both
    steps). The two differ by up to 6e-8 m, first at 4 columns (N = 10..16).

    Shapes:
        output: (n_agents, 2) float32

    Raises:
        ValueError: For an unknown precision.
    """
    if precision not in ("float32", "float64"):
        raise ValueError(f"grid_offsets: precision must be float32 or float64, got {precision!r}")
    cols = math.ceil(math.sqrt(n_agents))
    rows = math.ceil(n_agents / cols)
    idx = torch.arange(n_agents)
    dtype = torch.float32 if precision == "float32" else torch.float64
    col = (idx % cols).to(dtype) - (cols - 1) / 2
    row = (idx // cols).to(dtype) - (rows - 1) / 2
    return (torch.stack([col, row], dim=-1) * spacing).float()


def start_centre(task: TaskConfig, seed: int) -> Tensor:
    """Swarm start centre of the episode with start-state seed ``seed``.

    ``spawn_center + spawn_std * z`` with ``z ~ N(0, I_2)`` drawn from a
    :class:`torch.Generator` seeded by ``seed`` alone. The swarm size plays no
    part: the same seed puts the centre of a 15- and of a 30-agent grid on the
    same point, which is what pairs evaluation episodes across N.

    Shapes:
        output: (2,) float32
    """
    gen = torch.Generator().manual_seed(int(seed))
    noise = torch.randn(2, generator=gen) * task.spawn_std
    return torch.tensor(task.spawn_center, dtype=torch.float32) + noise


def goal_distance(pos: Tensor, goal: Tensor) -> Tensor:
    """Euclidean distance of each agent to the goal.

    Shapes:
        pos: (..., N, 2), goal: (2,) -> (..., N)
    """
    return torch.linalg.vector_norm(pos - goal, dim=-1)


def task_reward(pos: Tensor, task: TaskConfig) -> Tensor:
    """Per-agent reward of Eq. (16) or Eq. (17).

    ``r_i = -||p_i - g|| - alpha max(0, d_thresh - d_i)`` where ``d_i`` is the
    distance to the obstacle centre, ``||p_i - o||`` (``penalty_from:
    centre``, the paper), or to its surface, ``||p_i - o|| - R -
    agent_radius`` (``surface``, the authors' code). Whether an agent learns
    from this value or from the swarm's sum is ``task.reward``, applied by
    the learner.

    Shapes:
        pos: (..., N, 2) -> (..., N)
    """
    goal = torch.tensor(task.goal, dtype=pos.dtype, device=pos.device)
    reward = -goal_distance(pos, goal)
    if task.has_obstacle:
        center = torch.tensor(task.obstacle_center, dtype=pos.dtype, device=pos.device)
        d_obs = torch.linalg.vector_norm(pos - center, dim=-1)
        if task.penalty_from == "surface":
            d_obs = d_obs - task.obstacle_radius - task.agent_radius
        reward = reward - task.alpha * torch.clamp(task.d_thresh - d_obs, min=0.0)
    return reward


def observe(pos: Tensor, vel: Tensor, task: TaskConfig) -> Tensor:
    """Every agent's observation in the task's frame (``task.obs_frame``).

    ``world``: ``[x, y, vx, vy, gx, gy]``; ``goal``: ``[x - gx, y - gy, vx,
    vy, 0, 0]`` (positions centred on the goal). With ``task.index_feature``
    the agent's index ``0..N-1`` follows as a float.

    Shapes:
        pos: (B, N, 2), vel: (B, N, 2) -> (B, N, task.n_obs)
    """
    b, n, _ = pos.shape
    goal = torch.tensor(task.goal, dtype=pos.dtype, device=pos.device).expand(b, n, 2)
    if task.obs_frame == "goal":
        parts = [pos - goal, vel, torch.zeros_like(goal)]
    else:
        parts = [pos, vel, goal]
    if task.index_feature:
        idx = torch.arange(n, dtype=pos.dtype, device=pos.device)
        parts.append(idx.view(1, n, 1).expand(b, n, 1))
    return torch.cat(parts, dim=-1)


def obstacle_collisions(pos: Tensor, center: Sequence[float], radius: float) -> Tensor:
    """Count the pairs (i, t) with ``||p_i^t - o|| <= radius`` (Section 5.2).

    With ``radius = R`` this is the paper's count; with ``R + agent radius +
    margin`` it counts physical contacts with the solid obstacle.

    Shapes:
        pos: (T, ..., N, 2) -> (...) integer counts over time and agents
    """
    c = torch.as_tensor(center, dtype=pos.dtype, device=pos.device)
    inside = torch.linalg.vector_norm(pos - c, dim=-1) <= radius
    return inside.sum(dim=(0, -1))


class SwarmScenario(BaseScenario):
    """Go-to-Position, or Obstacle Avoidance when the task has an obstacle.

    Keyword arguments of :meth:`make_world` (all required, leftovers raise):
    ``task`` (:class:`TaskConfig`) and ``n_agents`` (int >= 1).
    """

    def make_world(self, batch_dim: int, device: torch.device, **kwargs) -> World:
        """Create agents, the goal marker and (if any) the solid obstacle."""
        task = kwargs.pop("task")
        n_agents = int(kwargs.pop("n_agents"))
        if kwargs:
            raise TypeError(f"SwarmScenario: unexpected keyword arguments {sorted(kwargs)}")
        if not isinstance(task, TaskConfig):
            raise TypeError(f"SwarmScenario: task must be a TaskConfig, got {type(task)}")
        if n_agents < 1:
            raise ValueError(f"SwarmScenario: n_agents must be >= 1, got {n_agents}")
        self.task = task
        self.n_agents = n_agents
        self.episode_seeds: list[int] | None = None
        self.episode_centres: Tensor | None = None  # explicit (B, 2) centres win over seeds
        self._fallback = torch.Generator().manual_seed(0)
        world = World(batch_dim, device, dt=task.dt, drag=task.drag)
        for i in range(n_agents):
            world.add_agent(
                Agent(
                    name=f"agent_{i}",
                    shape=Sphere(task.agent_radius),
                    collide=True,
                    u_range=task.u_range,
                    discrete_action_nvec=[3, 3],
                    color=Color.GREEN,
                )
            )
        self.goal = Landmark("goal", collide=False, shape=Sphere(0.03), color=Color.BLACK)
        world.add_landmark(self.goal)
        self.obstacle = None
        if task.has_obstacle:
            self.obstacle = Landmark(
                "obstacle", collide=True, movable=False,
                shape=Sphere(task.obstacle_radius), color=Color.RED,
            )
            world.add_landmark(self.obstacle)
        self.goal_pos = torch.tensor(task.goal, dtype=torch.float32, device=device)
        self.offsets = grid_offsets(n_agents, task.spacing, task.grid_offsets).to(device)
        self.spawn_center = torch.tensor(task.spawn_center, dtype=torch.float32, device=device)
        self._reward_cache: Tensor | None = None
        return world

    def spawn_centres(self, env_indices: Sequence[int]) -> Tensor:
        """Start centre of each environment: given (:attr:`episode_centres`) or from its seed.

        Shapes:
            output: (len(env_indices), 2)
        """
        if self.episode_centres is not None:
            return self.episode_centres[list(env_indices)].to(self.world.device)
        out = []
        for i in env_indices:
            if self.episode_seeds is not None:
                out.append(start_centre(self.task, int(self.episode_seeds[i])))
            else:
                noise = torch.randn(2, generator=self._fallback) * self.task.spawn_std
                out.append(self.spawn_center.cpu() + noise)
        return torch.stack(out).to(self.world.device)

    def reset_world_at(self, env_index: int | None = None) -> None:
        """Place the swarm on its grid around a seeded random centre; zero velocities."""
        envs = range(self.world.batch_dim) if env_index is None else [env_index]
        centres = self.spawn_centres(list(envs))  # (E, 2)
        for j, agent in enumerate(self.world.agents):
            pos = centres + self.offsets[j]
            if env_index is None:
                agent.set_pos(pos, batch_index=None)
                agent.set_vel(torch.zeros_like(pos), batch_index=None)
            else:
                agent.set_pos(pos[0], batch_index=env_index)
                agent.set_vel(torch.zeros(2, device=pos.device), batch_index=env_index)
        goal = self.goal_pos.expand(len(envs), 2)
        self.goal.set_pos(goal if env_index is None else goal[0], batch_index=env_index)
        if self.obstacle is not None:
            c = torch.tensor(self.task.obstacle_center, device=self.world.device)
            c = c.expand(len(envs), 2)
            self.obstacle.set_pos(c if env_index is None else c[0], batch_index=env_index)
        self._reward_cache = None

    def positions(self) -> Tensor:
        """All agent positions.

        Shapes:
            output: (batch_dim, N, 2)
        """
        return torch.stack([a.state.pos for a in self.world.agents], dim=1)

    def swarm_observation(self) -> Tensor:
        """Every agent's :meth:`observation` at once (:func:`observe`).

        Shapes:
            output: (batch_dim, N, task.n_obs)
        """
        agents = self.world.agents
        pos = torch.stack([a.state.pos for a in agents], dim=1)
        vel = torch.stack([a.state.vel for a in agents], dim=1)
        return observe(pos, vel, self.task)

    def swarm_reward(self) -> Tensor:
        """Every agent's :meth:`reward` at once (Eq. 16/17).

        Shapes:
            output: (batch_dim, N)
        """
        self._reward_cache = task_reward(self.positions(), self.task)
        return self._reward_cache

    def observation(self, agent: Agent) -> Tensor:
        """One agent's row of :func:`observe`, shape (batch_dim, task.n_obs)."""
        idx = int(agent.name.rsplit("_", 1)[1])
        if not self.task.index_feature and self.task.obs_frame == "world":
            goal = self.goal_pos.expand(agent.state.pos.shape[0], 2)
            return torch.cat([agent.state.pos, agent.state.vel, goal], dim=-1)
        return self.swarm_observation()[:, idx]

    def reward(self, agent: Agent) -> Tensor:
        """Eq. (16)/(17) for one agent, shape (batch_dim,); computed once per step for all."""
        idx = int(agent.name.rsplit("_", 1)[1])
        if idx == 0 or self._reward_cache is None:
            self._reward_cache = task_reward(self.positions(), self.task)
        return self._reward_cache[:, idx]

    def done(self) -> Tensor:
        """Episodes only time out (``max_steps``); never terminal."""
        return torch.zeros(self.world.batch_dim, dtype=torch.bool, device=self.world.device)

    def info(self, agent: Agent) -> dict:
        """No per-step info (metrics are computed from positions)."""
        return {}
