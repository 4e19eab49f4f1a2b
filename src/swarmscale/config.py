"""Typed, validated study configuration.

One value has one home: ``config/config.yaml`` holds it, the JSON Schema
``schemas/config.schema.yaml`` type-checks it, and the frozen dataclasses here
carry it into the code. Snakemake (``workflow/rules/common.smk``) and the CLI
both validate through :func:`validate_config`, so a bad key fails the same way
everywhere, before any job runs.

A *variant* is a name mapped to flat overrides of :class:`ModelConfig`,
:class:`TrainConfig` fields (``variants: {k3: {k: 3}}``); :meth:`StudyConfig.run`
resolves ``(task, variant, seed)`` into the fully resolved :class:`RunConfig`
that a training or evaluation job uses, stores in its checkpoint and hashes
into its Parquet metadata.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

TASKS = ("go_to_position", "obstacle_avoidance")
"""Task names known to :mod:`swarmscale.sim.tasks`."""

AGGREGATORS = ("gat", "gcn", "sage", "mean", "max", "sum", "none")
"""Message-passing layers known to :mod:`swarmscale.policy.model` (``none`` = no communication)."""

BASELINES = ("random", "greedy")
"""Non-learned policies evaluated as variants (see :mod:`swarmscale.policy.baselines`)."""

TRAIN_SEED_BASE = 10_000_000
"""First training start-state seed: episode e of seed s starts from BASE + SEEDS_PER_RUN s + e."""
SEEDS_PER_RUN = 100_000
"""Start-state seeds reserved per training seed (the most episodes one run may have)."""


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the offending key."""


def _tuple2(value: Iterable[float], key: str) -> tuple[float, float]:
    out = tuple(float(v) for v in value)
    if len(out) != 2:
        raise ConfigError(f"{key}: expected two numbers [x, y], got {list(value)!r}")
    return out  # type: ignore[return-value]


@dataclass(frozen=True)
class TaskConfig:
    """Geometry, reward and physics of one swarm task (both VMAS scenarios)."""

    name: str
    """Task name: ``go_to_position`` or ``obstacle_avoidance``."""
    goal: tuple[float, float] = (-0.8, 0.8)
    """Goal position g in metres (paper Table 2: (0.8, 0.8) with signs dropped)."""
    spawn_center: tuple[float, float] = (0.9, -0.9)
    """Mean of the swarm's start centre in metres."""
    spawn_std: float = 0.4
    """Std of the Gaussian noise added to the start centre, per episode (metres)."""
    spacing: float = 0.15
    """Spacing of the square start grid around the centre (metres)."""
    obstacle_center: tuple[float, float] | None = None
    """Obstacle centre o in metres; ``None`` for a task without obstacle."""
    obstacle_radius: float = 0.2
    """Obstacle radius R in metres (paper Table 2: 0.2)."""
    alpha: float = 2.5
    """Weight of the obstacle penalty in Eq. (17) (paper: 2.5)."""
    d_thresh: float = 0.3
    """Penalty threshold distance d_thresh of Eq. (17), centre to centre (metres)."""
    max_steps: int = 100
    """Episode length in steps (paper: at most 100)."""
    agent_radius: float = 0.05
    """Agent disc radius in metres (VMAS default)."""
    dt: float = 0.1
    """Simulation step in seconds (VMAS default)."""
    drag: float = 0.25
    """Linear drag of the VMAS world (VMAS default)."""
    u_range: float = 1.0
    """Force magnitude per axis of a discrete action (VMAS default)."""
    contact_margin: float = 0.01
    """Extra distance (metres) within which two bodies count as in contact."""
    reward: str = "individual"
    """What each agent learns from: individual (its own Eq. 16/17 reward, the paper) or shared
    (the swarm's sum, every agent the same value: the authors' Go-to-Position reward)."""
    penalty_from: str = "centre"
    """Where Eq. (17)'s obstacle distance is measured from: centre (||p_i - o||, the paper) or
    surface (||p_i - o|| - R - agent_radius, the authors' code, with d_thresh 1.0)."""
    train_spawn_std: float | None = None
    """Start-centre noise of training and validation episodes (metres); None = spawn_std. The
    authors' Obstacle Avoidance trained from one fixed start (0) and tested with noise."""
    eval_max_steps: int | None = None
    """Length of evaluation episodes in steps; None = max_steps (the authors tested
    Go-to-Position for 50 steps)."""
    obs_frame: str = "world"
    """Frame of an agent's position and goal in its observation: world ([x, y, vx, vy, gx, gy],
    the authors' code) or goal ([x - gx, y - gy, vx, vy, 0, 0]: centred on the goal, one
    reading of the paper's "normalized to a local frame")."""
    index_feature: bool = False
    """Append the agent's index 0..N-1 as a 7th observation feature, unnormalised (the authors'
    code; it breaks permutation invariance). The model's n_obs must then be 7."""

    def __post_init__(self) -> None:
        if self.name not in TASKS:
            raise ConfigError(f"task: unknown task {self.name!r}; expected one of {TASKS}")
        object.__setattr__(self, "goal", _tuple2(self.goal, "goal"))
        object.__setattr__(self, "spawn_center", _tuple2(self.spawn_center, "spawn_center"))
        if self.obstacle_center is not None:
            object.__setattr__(
                self, "obstacle_center", _tuple2(self.obstacle_center, "obstacle_center")
            )
        if self.name == "obstacle_avoidance" and self.obstacle_center is None:
            raise ConfigError("tasks.obstacle_avoidance.obstacle_center: required for this task")
        for key in ("spawn_std", "alpha", "d_thresh", "contact_margin"):
            if getattr(self, key) < 0:
                raise ConfigError(f"{key}: must be >= 0, got {getattr(self, key)}")
        for key in ("spacing", "obstacle_radius", "agent_radius", "dt", "u_range"):
            if getattr(self, key) <= 0:
                raise ConfigError(f"{key}: must be > 0, got {getattr(self, key)}")
        if self.max_steps < 1:
            raise ConfigError(f"max_steps: must be >= 1, got {self.max_steps}")
        if self.reward not in ("individual", "shared"):
            raise ConfigError(f"reward: unknown mode {self.reward!r}; expected individual | shared")
        if self.penalty_from not in ("centre", "surface"):
            raise ConfigError(f"penalty_from: expected centre | surface, got {self.penalty_from!r}")
        if self.train_spawn_std is not None and self.train_spawn_std < 0:
            raise ConfigError(f"train_spawn_std: must be >= 0 or null, got {self.train_spawn_std}")
        if self.eval_max_steps is not None and self.eval_max_steps < 1:
            raise ConfigError(f"eval_max_steps: must be >= 1 or null, got {self.eval_max_steps}")
        if self.obs_frame not in ("world", "goal"):
            raise ConfigError(f"obs_frame: expected world | goal, got {self.obs_frame!r}")

    @property
    def has_obstacle(self) -> bool:
        """Whether the task has an obstacle."""
        return self.obstacle_center is not None

    @property
    def n_obs(self) -> int:
        """Observation width per agent: 6, plus 1 with the agent-index feature."""
        return 6 + int(self.index_feature)

    @property
    def test_steps(self) -> int:
        """Steps of an evaluation episode (``eval_max_steps``, else ``max_steps``)."""
        return self.max_steps if self.eval_max_steps is None else int(self.eval_max_steps)

    def for_training(self) -> TaskConfig:
        """This task as training and validation episodes see it (``train_spawn_std``)."""
        if self.train_spawn_std is None or self.train_spawn_std == self.spawn_std:
            return self
        return dataclasses.replace(self, spawn_std=float(self.train_spawn_std),
                                   train_spawn_std=None)

    def for_evaluation(self) -> TaskConfig:
        """This task as evaluation episodes see it (``eval_max_steps``)."""
        if self.eval_max_steps is None or self.eval_max_steps == self.max_steps:
            return self
        return dataclasses.replace(self, max_steps=int(self.eval_max_steps), eval_max_steps=None)


@dataclass(frozen=True)
class ModelConfig:
    """Graph Q-network architecture and the k-NN neighbourhood it reads."""

    aggregator: str = "gat"
    """Message-passing layer: gat, gcn, sage, mean, max, sum, or none (no communication)."""
    hidden: int = 32
    """Width d of the message-passing embeddings (paper: 32)."""
    layers: int = 1
    """Number K of message-passing layers / communication rounds (paper: 1)."""
    dropout: float = 0.1
    """Dropout on the embedding after each message-passing layer (paper: 0.1)."""
    head_hidden: int = 32
    """Width of each hidden layer of the MLP head (paper: 32)."""
    head_layers: int = 2
    """Number of hidden layers of the MLP head (paper: 2, ReLU)."""
    activation: str = "relu"
    """Non-linearity after each message-passing layer (relu, tanh or elu; paper: unstated)."""
    self_loops: bool = True
    """Whether a node also attends to / aggregates its own embedding (paper: unstated)."""
    k: int = 5
    """Neighbours per agent in the k-NN graph, recomputed every step (paper: 5)."""
    train_graph: str = "knn"
    """Graph of training and validation: knn (the paper) or complete (the authors' code: every
    other agent, plus one (0, 0) edge, independent of positions)."""
    test_graph: str = "knn"
    """Graph of evaluation: knn (the paper, decentralised execution of Algorithm 2) or authors
    (k nearest including self, every edge in both directions, plus (0, 0); duplicates count)."""
    n_obs: int = 6
    """Observation width [x, y, vx, vy, gx, gy] (fixed by the tasks)."""
    n_actions: int = 9
    """Number of discrete actions (fixed by the tasks)."""

    def __post_init__(self) -> None:
        if self.aggregator not in AGGREGATORS:
            raise ConfigError(
                f"aggregator: unknown aggregator {self.aggregator!r}; expected one of {AGGREGATORS}"
            )
        if self.train_graph not in ("knn", "complete"):
            raise ConfigError(f"train_graph: expected knn | complete, got {self.train_graph!r}")
        if self.test_graph not in ("knn", "authors"):
            raise ConfigError(f"test_graph: expected knn | authors, got {self.test_graph!r}")
        if self.activation not in ("relu", "tanh", "elu"):
            raise ConfigError(f"activation: unknown activation {self.activation!r}")
        for key in ("hidden", "layers", "head_hidden", "k", "n_obs", "n_actions"):
            if getattr(self, key) < 1:
                raise ConfigError(f"{key}: must be >= 1, got {getattr(self, key)}")
        if self.head_layers < 0:
            raise ConfigError(f"head_layers: must be >= 0, got {self.head_layers}")
        if not 0.0 <= self.dropout < 1.0:
            raise ConfigError(f"dropout: must be in [0, 1), got {self.dropout}")


@dataclass(frozen=True)
class TrainConfig:
    """DGQL training hyperparameters (Algorithm 1, paper Table 2)."""

    episodes: int = 1000
    """Training episodes T_max (paper: 1000)."""
    n_agents: int = 10
    """Training swarm size N_train (paper: 10)."""
    n_agents_range: tuple[int, int] | None = None
    """Scale-aware training: draw N per episode batch uniformly from [lo, hi] (None = fixed)."""
    num_envs: int = 10
    """Episodes collected in parallel in one VMAS batch; totals are unchanged (1 = paper)."""
    lr: float = 1e-3
    """Adam learning rate (paper: 1e-3)."""
    buffer_capacity: int = 1_000_000
    """Replay capacity in whole-swarm transitions (paper: 1e6)."""
    batch_size: int = 32
    """Transitions per gradient step (paper: 32)."""
    gamma: float = 0.99
    """Discount factor (paper: 0.99)."""
    target_update: int = 200
    """Hard target-network update period, in target_update_unit (paper: 200)."""
    target_update_unit: str = "grad_steps"
    """What target_update counts: grad_steps (gradient steps, our reading of the paper) or
    env_steps (environment steps of the whole run, one global counter: the authors' code)."""
    eps_start: float = 1.0
    """epsilon_0 of epsilon = max(eps_min, eps_start * exp(-eps_decay * episode)) (paper: 1)."""
    eps_min: float = 0.01
    """epsilon_min (paper: 0.01)."""
    eps_decay: float = 1e-3
    """Decay rate lambda per episode (paper: 1e-3)."""
    eps_lag: int = 0
    """Episodes the schedule lags: episode e uses epsilon(e - eps_lag), eps_start before (the
    authors' code decays after each episode, so its episodes 0 and 1 both use eps_start: 1)."""
    exploration: str = "per_agent"
    """epsilon-greedy draw: per_agent (paper) or joint (one draw for the whole swarm)."""
    grad_clip: float | None = None
    """Gradient-norm clipping threshold (None = off, as in the paper)."""
    learning_starts: int = 32
    """Transitions in the buffer before the first gradient step (= one batch)."""
    updates_per_step: int = 1
    """Gradient steps per collected environment step (paper: 1)."""
    validate_every: int = 10
    """Run greedy validation every this many episodes (and after the last)."""
    validation_episodes: int = 8
    """Greedy validation episodes per validation round (fixed seeds)."""
    validation_seed: int = 900_000
    """Base seed of the validation episodes' start states."""
    checkpoint: str = "best"
    """Weights saved as policy.pt: best (the best validation return, the paper) or final (the
    weights after the last episode, the authors' code)."""
    backend: str = "dense"
    """Forward of the learning step: dense (k-NN gather form, tested equal to PyG) or pyg
    (the PyG layers, the reference; eager only, seed by seed)."""
    compile: bool = True
    """Compile the learning step of every aggregator (gradient step, target and acting
    forwards) with torch inductor: same maths, float rounding differs from eager; needs a
    C++ compiler. With false, the same step runs eagerly."""

    def __post_init__(self) -> None:
        for key in (
            "episodes", "n_agents", "num_envs", "buffer_capacity", "batch_size",
            "target_update", "updates_per_step", "validate_every", "validation_episodes",
        ):
            if getattr(self, key) < 1:
                raise ConfigError(f"{key}: must be >= 1, got {getattr(self, key)}")
        if self.n_agents < 2:
            raise ConfigError(f"n_agents: a swarm needs at least 2 agents, got {self.n_agents}")
        if self.n_agents_range is not None:
            lo, hi = (int(v) for v in self.n_agents_range)
            if not 2 <= lo <= hi:
                raise ConfigError(f"n_agents_range: need 2 <= lo <= hi, got {[lo, hi]}")
            object.__setattr__(self, "n_agents_range", (lo, hi))
        if not 0.0 <= self.gamma <= 1.0:
            raise ConfigError(f"gamma: must be in [0, 1], got {self.gamma}")
        if self.lr <= 0:
            raise ConfigError(f"lr: must be > 0, got {self.lr}")
        if not 0.0 <= self.eps_min <= self.eps_start <= 1.0:
            raise ConfigError("eps_min/eps_start: need 0 <= eps_min <= eps_start <= 1")
        if self.target_update_unit not in ("grad_steps", "env_steps"):
            raise ConfigError(f"target_update_unit: expected grad_steps | env_steps, got "
                              f"{self.target_update_unit!r}")
        if self.eps_lag < 0:
            raise ConfigError(f"eps_lag: must be >= 0, got {self.eps_lag}")
        if self.checkpoint not in ("best", "final"):
            raise ConfigError(f"checkpoint: expected best | final, got {self.checkpoint!r}")
        if self.exploration not in ("per_agent", "joint"):
            raise ConfigError(f"exploration: unknown mode {self.exploration!r}")
        if self.backend not in ("pyg", "dense"):
            raise ConfigError(f"backend: unknown backend {self.backend!r}")
        if self.backend == "pyg" and self.compile:
            raise ConfigError("backend: pyg runs eager only; set compile: false")
        if self.grad_clip is not None and self.grad_clip <= 0:
            raise ConfigError(f"grad_clip: must be > 0 or null, got {self.grad_clip}")
        if self.learning_starts < self.batch_size:
            raise ConfigError("learning_starts: must be >= batch_size")

    def epsilon(self, episode: int) -> float:
        """Exploration rate of an episode: max(eps_min, eps_start exp(-eps_decay (e - eps_lag))).

        Episodes before ``eps_lag`` use ``eps_start``.
        """
        import math

        e = int(episode) - int(self.eps_lag)
        if e < 0:
            return self.eps_start
        return max(self.eps_min, self.eps_start * math.exp(-self.eps_decay * e))


@dataclass(frozen=True)
class EvalConfig:
    """Zero-shot evaluation protocol."""

    n_agents: tuple[int, ...] = (10, *range(15, 31))
    """Swarm sizes to evaluate (the training size and 15..30)."""
    episodes: int = 32
    """Greedy episodes per (task, variant, seed, N), one VMAS batch."""
    seed: int = 1_000_000
    """Base seed: episode e at size N of a task starts from the same state for every policy."""
    goal_radius: float = 0.1
    """Radius around the goal that counts as 'arrived' (frac_in_goal), metres."""
    distance_threshold: float = 0.2
    """Mean goal distance that defines time_to_threshold, metres."""
    record_episodes: int = 4
    """Episodes per job whose positions go to positions.parquet (the MCAP holds all)."""
    hit_radius: float = 0.3
    """Centre distance to the obstacle (metres) within which an agent-step counts as a hit in
    obstacle_hits: the authors' count (surface distance <= 0.2 with their 0.05 m obstacle)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_agents", tuple(int(n) for n in self.n_agents))
        if not self.n_agents:
            raise ConfigError("evaluate.n_agents: the list of swarm sizes is empty")
        bad = [n for n in self.n_agents if n < 2]
        if bad:
            raise ConfigError(f"evaluate.n_agents: swarm sizes must be >= 2, got {bad}")
        if self.episodes < 1:
            raise ConfigError(f"evaluate.episodes: must be >= 1, got {self.episodes}")
        if not self.hit_radius > 0:
            raise ConfigError(f"evaluate.hit_radius: must be > 0, got {self.hit_radius}")


@dataclass(frozen=True)
class RunConfig:
    """Everything one (task, variant, seed) job needs, fully resolved."""

    task: TaskConfig
    """The task's geometry, reward and physics."""
    model: ModelConfig
    """The policy network."""
    train: TrainConfig
    """The training hyperparameters."""
    variant: str
    """Variant name (a key of ``variants``, or a baseline)."""
    seed: int
    """Training seed."""

    def __post_init__(self) -> None:
        if self.model.n_obs != self.task.n_obs:
            raise ConfigError(
                f"model.n_obs: the task {self.task.name} observes {self.task.n_obs} features per "
                f"agent (index_feature: {str(self.task.index_feature).lower()}), model.n_obs is "
                f"{self.model.n_obs}; set n_obs: {self.task.n_obs}"
            )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable dict of the resolved config."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunConfig:
        """Inverse of :meth:`to_dict`."""
        return cls(
            task=TaskConfig(**data["task"]),
            model=ModelConfig(**data["model"]),
            train=TrainConfig(**data["train"]),
            variant=str(data["variant"]),
            seed=int(data["seed"]),
        )

    @property
    def hash(self) -> str:
        """Short sha256 of the canonical JSON of this config."""
        return config_hash(self.to_dict())


MODEL_KEYS = tuple(f.name for f in dataclasses.fields(ModelConfig))
TRAIN_KEYS = tuple(f.name for f in dataclasses.fields(TrainConfig))
TASK_KEYS = tuple(f.name for f in dataclasses.fields(TaskConfig) if f.name != "name")
VARIANT_KEYS = MODEL_KEYS + TRAIN_KEYS + TASK_KEYS
"""Keys a variant may override (flat: model, train and task fields have distinct names; task
keys may also be given per task under the variant's ``tasks:``)."""


@dataclass(frozen=True)
class StudyConfig:
    """The whole study: which jobs exist and how each one is configured."""

    tasks: tuple[str, ...]
    """Tasks in the study."""
    seeds: tuple[int, ...]
    """Training seeds of the main variants."""
    variants: tuple[str, ...]
    """Main variants trained and evaluated with every seed (the paper: dgql)."""
    baselines: tuple[str, ...]
    """Non-learned policies evaluated on the same episodes."""
    ablation_seeds: tuple[int, ...]
    """Training seeds of ablation variants."""
    ablation_groups: dict[str, tuple[str, ...]]
    """Enabled ablation groups (``ablations.run``) -> variants compared in that group."""
    variant_overrides: dict[str, dict[str, Any]]
    """Variant name -> flat overrides of model/train fields."""
    task_configs: dict[str, TaskConfig]
    """Task name -> resolved task config."""
    model: ModelConfig
    """Default policy network (the paper's)."""
    train: TrainConfig
    """Default training hyperparameters (the paper's)."""
    evaluate: EvalConfig
    """Evaluation protocol."""
    raw: dict[str, Any] = field(repr=False, compare=False, default_factory=dict)
    """The validated config dict (for sections other modules own: bench, report)."""

    @classmethod
    def from_dict(cls, cfg: Mapping[str, Any]) -> StudyConfig:
        """Build from a schema-valid config dict, raising :class:`ConfigError` on bad values."""
        study = cfg["study"]
        env = dict(cfg["env"])
        task_configs = {}
        for name in study["tasks"]:
            if name not in cfg["tasks"]:
                raise ConfigError(f"tasks.{name}: study.tasks names it but it has no section")
            task_configs[name] = TaskConfig(name=name, **env, **cfg["tasks"][name])
        overrides = {name: dict(v or {}) for name, v in cfg["variants"].items()}
        for name in overrides:
            if name in BASELINES:
                raise ConfigError(f"variants.{name}: the name is reserved for a baseline")
        ablations = cfg.get("ablations", {})
        defined = {g: tuple(v) for g, v in ablations.get("groups", {}).items()}
        enabled = ablations.get("run", list(defined))
        for g in enabled:
            if g not in defined:
                raise ConfigError(
                    f"ablations.run: unknown ablation group {g!r}; define it in groups"
                )
        groups = {g: defined[g] for g in enabled}
        for where, names in [("study.variants", study["variants"])] + [
            (f"ablations.groups.{g}", v) for g, v in groups.items()
        ]:
            for name in names:
                if name not in overrides:
                    raise ConfigError(f"{where}: unknown variant {name!r}; define it in variants")
        for name in study.get("baselines", []):
            if name not in BASELINES:
                raise ConfigError(f"study.baselines: unknown baseline {name!r}")
        self = cls(
            tasks=tuple(study["tasks"]),
            seeds=tuple(int(s) for s in study["seeds"]),
            variants=tuple(study["variants"]),
            baselines=tuple(study.get("baselines", ())),
            ablation_seeds=tuple(int(s) for s in cfg.get("ablations", {}).get("seeds", ())),
            ablation_groups=groups,
            variant_overrides=overrides,
            task_configs=task_configs,
            model=ModelConfig(**cfg["model"]),
            train=TrainConfig(**cfg["train"]),
            evaluate=EvalConfig(**cfg["evaluate"]),
            raw=copy.deepcopy(dict(cfg)),
        )
        for name in overrides:  # resolve every variant once so bad overrides fail now
            self.resolve(name)
            for task in self.tasks:
                self.run(task, name, 0)
        self._check_seed_ranges()
        return self

    def seed_ranges(self) -> dict[str, list[tuple[int, int, str]]]:
        """Half-open ranges ``[lo, hi)`` of the start-state seeds each stage uses.

        Returns:
            ``{"train": [...], "validation": [...], "evaluation": [...]}``, each
            range with the config keys it comes from.
        """
        out: dict[str, list[tuple[int, int, str]]] = {"train": [], "validation": [],
                                                      "evaluation": []}
        variants = dict.fromkeys([*self.variants, *self.ablation_variants])
        for v in variants:
            _, tr = self.resolve(v)
            seeds = self.seeds if v in self.variants else self.ablation_seeds
            for s in seeds:
                lo = TRAIN_SEED_BASE + SEEDS_PER_RUN * int(s)
                out["train"].append((lo, lo + tr.episodes,
                                     f"training seed {s} of variant {v} ({tr.episodes} episodes)"))
            lo = tr.validation_seed
            out["validation"].append((lo, lo + tr.validation_episodes,
                                      f"train.validation_seed/validation_episodes of variant {v}"))
        ev = self.evaluate
        out["evaluation"].append((ev.seed, ev.seed + ev.episodes, "evaluate.seed/episodes"))
        return out

    def _check_seed_ranges(self) -> None:
        """Training, validation and evaluation must never share a start state."""
        for v in dict.fromkeys([*self.variants, *self.ablation_variants]):
            episodes = self.resolve(v)[1].episodes
            if episodes > SEEDS_PER_RUN:
                raise ConfigError(f"train.episodes: at most {SEEDS_PER_RUN} per run (the seed "
                                  f"block of one training seed), got {episodes} for variant {v}")
        bad = [s for s in (*self.seeds, *self.ablation_seeds) if int(s) < 0]
        if bad:
            raise ConfigError(f"study.seeds/ablations.seeds: training seeds must be >= 0, "
                              f"got {bad}")
        ranges = self.seed_ranges()
        stages = list(ranges)
        for i, a in enumerate(stages):
            for b in stages[i + 1:]:
                for lo1, hi1, what1 in ranges[a]:
                    for lo2, hi2, what2 in ranges[b]:
                        if lo1 < hi2 and lo2 < hi1:
                            raise ConfigError(
                                f"seed ranges overlap: {a} seeds [{lo1}, {hi1}) ({what1}) and "
                                f"{b} seeds [{lo2}, {hi2}) ({what2}) would share start states; "
                                "move evaluate.seed or train.validation_seed"
                            )

    def resolve(self, variant: str) -> tuple[ModelConfig, TrainConfig]:
        """Apply a variant's model and train overrides to the default configs."""
        over = self._overrides(variant)
        try:
            model = dataclasses.replace(
                self.model, **{k: v for k, v in over.items() if k in MODEL_KEYS}
            )
            train = dataclasses.replace(
                self.train, **{k: v for k, v in over.items() if k in TRAIN_KEYS}
            )
        except ConfigError as err:
            raise ConfigError(f"variants.{variant}.{err}") from None
        return model, train

    def task_config(self, task: str, variant: str | None = None) -> TaskConfig:
        """The task as a variant trains and is evaluated on it (the study's for None/baselines).

        A variant's flat task keys apply to every task; its ``tasks: {task: {...}}``
        entries to that task only (they win over the flat ones).
        """
        if task not in self.task_configs:
            raise ConfigError(f"task: {task!r} is not in study.tasks {self.tasks}")
        base = self.task_configs[task]
        if variant is None or variant in BASELINES:
            return base
        over = self._overrides(variant)
        per_task = dict((over.get("tasks") or {}).get(task) or {})
        flat = {k: v for k, v in over.items() if k in TASK_KEYS}
        try:
            return dataclasses.replace(base, **{**flat, **per_task})
        except ConfigError as err:
            raise ConfigError(f"variants.{variant}.{err}") from None

    def _overrides(self, variant: str) -> dict[str, Any]:
        if variant not in self.variant_overrides:
            raise ConfigError(f"variants: unknown variant {variant!r}")
        over = self.variant_overrides[variant]
        unknown = sorted(set(over) - set(VARIANT_KEYS) - {"tasks"})
        if unknown:
            raise ConfigError(f"variants.{variant}: unknown override key(s) {unknown}")
        for task, keys in (over.get("tasks") or {}).items():
            if task not in TASKS:
                raise ConfigError(f"variants.{variant}.tasks: unknown task {task!r}")
            bad = sorted(set(keys or {}) - set(TASK_KEYS))
            if bad:
                raise ConfigError(f"variants.{variant}.tasks.{task}: unknown task key(s) {bad}")
        return over

    def run(self, task: str, variant: str, seed: int) -> RunConfig:
        """The resolved config of one (task, variant, seed) training job."""
        model, train = self.resolve(variant)
        return RunConfig(self.task_config(task, variant), model, train, variant, int(seed))

    @property
    def ablation_variants(self) -> tuple[str, ...]:
        """Variants of all ablation groups that are not main variants, in first-seen order."""
        seen: dict[str, None] = {}
        for names in self.ablation_groups.values():
            for name in names:
                if name not in self.variants:
                    seen.setdefault(name)
        return tuple(seen)

    def applies(self, task: str, variant: str) -> bool:
        """Whether an ablation variant changes anything for ``task``.

        A variant whose overrides leave the task, model and training config of
        ``task`` as the defaults (an obstacle setting, for Go-to-Position) would
        only retrain the default policy under another name: it is not trained
        or evaluated for that task. Main variants and baselines always apply.
        """
        if variant in self.variants or variant in BASELINES:
            return True
        run = self.run(task, variant, 0)
        return (run.task, run.model, run.train) != (self.task_configs[task], self.model,
                                                     self.train)

    def train_jobs(self) -> list[tuple[str, str, int]]:
        """Every (task, variant, seed) to train: main variants x seeds, ablations x their seeds.

        Ablation variants that change nothing for a task (:meth:`applies`) are left out there.
        """
        jobs = [(t, v, s) for t in self.tasks for v in self.variants for s in self.seeds]
        jobs += [
            (t, v, s) for t in self.tasks for v in self.ablation_variants
            for s in self.ablation_seeds if self.applies(t, v)
        ]
        return jobs

    def eval_jobs(self) -> list[tuple[str, str, int, int]]:
        """Every (task, variant, seed, N) to evaluate, baselines included (with main seeds)."""
        jobs = [(t, v, s, n) for (t, v, s) in self.train_jobs() for n in self.evaluate.n_agents]
        jobs += [
            (t, b, s, n) for t in self.tasks for b in self.baselines for s in self.seeds
            for n in self.evaluate.n_agents
        ]
        return jobs


def schema_path() -> Path:
    """Path of the packaged JSON Schema (``workflow/schemas`` links to the same file)."""
    return Path(str(resources.files("swarmscale") / "schemas" / "config.schema.yaml"))


def deep_merge(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """Merge ``update`` into ``base`` recursively, as Snakemake merges ``--configfile``."""
    out = copy.deepcopy(dict(base))
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def load_config(paths: Iterable[str | Path]) -> dict[str, Any]:
    """Read and deep-merge YAML config files in order (later files override)."""
    merged: dict[str, Any] = {}
    for path in paths:
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"config file not found: {path}")
        with path.open() as fh:
            data = yaml.safe_load(fh) or {}
        if not isinstance(data, Mapping):
            raise ConfigError(f"{path}: top level must be a mapping")
        merged = deep_merge(merged, data)
    return merged


def schema_errors(cfg: Mapping[str, Any]) -> list[str]:
    """All JSON-Schema violations of ``cfg``, each prefixed with the dotted key path."""
    import jsonschema

    with schema_path().open() as fh:
        schema = yaml.safe_load(fh)
    validator = jsonschema.Draft202012Validator(schema)
    messages = []
    for err in sorted(validator.iter_errors(cfg), key=lambda e: list(map(str, e.path))):
        where = ".".join(str(p) for p in err.absolute_path) or "<top level>"
        messages.append(f"{where}: {err.message}")
    return messages


def validate_config(cfg: Mapping[str, Any]) -> StudyConfig:
    """Validate a config dict against the schema and the dataclasses.

    Snakemake's ``common.smk`` first runs ``snakemake.utils.validate`` with the
    same schema file (for its own error report) and then calls this; the CLI
    calls this directly. Both therefore reject exactly the same configs.

    Raises:
        ConfigError: naming every offending key.
    """
    errors = schema_errors(cfg)
    if errors:
        raise ConfigError("invalid config:\n  " + "\n  ".join(errors))
    return StudyConfig.from_dict(cfg)


def config_hash(data: Mapping[str, Any]) -> str:
    """Short sha256 (16 hex digits) of the canonical JSON of ``data``."""
    blob = json.dumps(data, sort_keys=True, separators=(",", ":"), default=list)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]
