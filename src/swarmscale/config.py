"""Typed, validated study configuration.

One value has one home. The frozen dataclasses here declare every key of
``config/config.yaml``: its type, default, bounds (field metadata, see
:mod:`swarmscale.fields`) and meaning (the string under the field).
:func:`schema_from_dataclasses` writes the JSON Schema
``schemas/config.schema.yaml`` from them (``make schema``; a test keeps the
committed file equal to it), and one generic check in each ``__post_init__``
applies the same bounds to configs built in code. Snakemake
(``workflow/rules/common.smk``) and the CLI both validate through
:func:`validate_config`, so a bad key fails the same way everywhere, before
any job runs.

A *variant* is a name mapped to flat overrides of :class:`ModelConfig`,
:class:`TrainConfig` fields (``variants: {k3: {k: 3}}``); :meth:`StudyConfig.run`
resolves ``(task, variant, seed)`` into the fully resolved :class:`RunConfig`
that a training or evaluation job uses, stores in its checkpoint and hashes
into its Parquet metadata.

This module does not import torch (the DAG parses without it).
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
from typing import Any, Literal, get_args

import yaml

from swarmscale.fields import (
    ConfigError,
    check_fields,
    object_schema,
    property_schemas,
    setting,
)

__all__ = [
    "AGGREGATORS", "AUTHORS_FILES", "AUTHORS_MODEL", "BASELINES", "TASKS", "AblationsSection",
    "BenchConfig", "ConfigError", "EvalConfig", "ImportsSection", "ModelConfig", "ReportConfig",
    "RunConfig", "StudyConfig", "StudySection", "TaskConfig", "TrainConfig",
    "authors_model_mismatches", "load_config", "schema_from_dataclasses", "validate_config",
]

TaskName = Literal["go_to_position", "obstacle_avoidance"]
Aggregator = Literal["gat", "gcn", "sage", "mean", "max", "sum", "none"]
Baseline = Literal["random", "greedy"]

TASKS: tuple[str, ...] = get_args(TaskName)
"""Task names known to :mod:`swarmscale.sim.tasks`."""

AGGREGATORS: tuple[str, ...] = get_args(Aggregator)
"""Message-passing layers known to :mod:`swarmscale.policy.model` (``none`` = no communication)."""

BASELINES: tuple[str, ...] = get_args(Baseline)
"""Non-learned policies evaluated as variants (see :mod:`swarmscale.policy.baselines`)."""

NAME = r"[A-Za-z0-9_]+"
"""What a variant name may contain (it becomes a path segment and a wildcard value)."""

TRAIN_SEED_BASE = 10_000_000
"""First training start-state seed: episode e of seed s starts from BASE + SEEDS_PER_RUN s + e."""
SEEDS_PER_RUN = 100_000
"""Start-state seeds reserved per training seed (the most episodes one run may have)."""


@dataclass(frozen=True)
class TaskConfig:
    """Geometry, reward and physics of one swarm task (both VMAS scenarios)."""

    name: TaskName
    """Task name: ``go_to_position`` or ``obstacle_avoidance``."""
    goal: tuple[float, float] = (-0.8, 0.8)
    """Goal position g in metres (paper Table 2: (0.8, 0.8) with signs dropped)."""
    spawn_center: tuple[float, float] = (0.9, -0.9)
    """Mean of the swarm's start centre in metres."""
    spawn_std: float = setting(0.4, ge=0)
    """Std of the Gaussian noise added to the start centre, per episode (metres)."""
    spacing: float = setting(0.15, gt=0)
    """Spacing of the square start grid around the centre (metres)."""
    obstacle_center: tuple[float, float] | None = setting(None, obstacle=True)
    """Obstacle centre o in metres; ``None`` for a task without obstacle."""
    obstacle_radius: float = setting(0.2, gt=0, obstacle=True)
    """Obstacle radius R in metres (paper Table 2: 0.2)."""
    alpha: float = setting(2.5, ge=0, obstacle=True)
    """Weight of the obstacle penalty in Eq. (17) (paper: 2.5)."""
    d_thresh: float = setting(0.3, ge=0, obstacle=True)
    """Penalty threshold distance d_thresh of Eq. (17), centre to centre (metres)."""
    max_steps: int = setting(100, ge=1, env=True)
    """Episode length in steps (paper: at most 100)."""
    agent_radius: float = setting(0.05, gt=0, env=True)
    """Agent disc radius in metres (VMAS default)."""
    dt: float = setting(0.1, gt=0, env=True)
    """Simulation step in seconds (VMAS default)."""
    drag: float = setting(0.25, ge=0, le=1, env=True)
    """Linear drag of the VMAS world (VMAS default)."""
    u_range: float = setting(1.0, gt=0, env=True)
    """Force magnitude per axis of a discrete action (VMAS default)."""
    contact_margin: float = setting(0.01, ge=0, env=True)
    """Extra distance (metres) within which two bodies count as in contact."""
    grid_offsets: Literal["float32", "float64"] = setting("float32", env=True, optional=True)
    """Precision of the start-grid offsets (column or row - (count - 1) / 2) * spacing before
    they are added to the float32 centre: float32 (computed in float32) or float64 (computed in
    double precision, then added: the authors' code); they differ by up to 6e-8 m."""
    reward: Literal["individual", "shared"] = setting("individual", optional=True)
    """What each agent learns from: individual (its own Eq. 16/17 reward, the paper) or shared
    (the swarm's sum, every agent the same value: the authors' Go-to-Position reward)."""
    penalty_from: Literal["centre", "surface"] = setting("centre", optional=True)
    """Where Eq. (17)'s obstacle distance is measured from: centre (||p_i - o||, the paper) or
    surface (||p_i - o|| - R - agent_radius, the authors' code, with d_thresh 1.0)."""
    train_spawn_std: float | None = setting(None, ge=0, optional=True)
    """Start-centre noise of training and validation episodes (metres); None = spawn_std. The
    authors' Obstacle Avoidance trained from one fixed start (0) and tested with noise."""
    eval_max_steps: int | None = setting(None, ge=1, optional=True)
    """Length of evaluation episodes in steps; None = max_steps (the authors tested
    Go-to-Position for 50 steps)."""
    obs_frame: Literal["world", "goal"] = setting("world", optional=True)
    """Frame of an agent's position and goal in its observation: world ([x, y, vx, vy, gx, gy],
    the authors' code) or goal ([x - gx, y - gy, vx, vy, 0, 0]: centred on the goal, one
    reading of the paper's "normalized to a local frame")."""
    index_feature: bool = setting(False, optional=True)
    """Append the agent's index 0..N-1 as a 7th observation feature, unnormalised (the authors'
    code; it breaks permutation invariance). The model's n_obs must then be 7."""

    def __post_init__(self) -> None:
        if self.name not in TASKS:
            raise ConfigError(f"task: unknown task {self.name!r}; expected one of {TASKS}")
        check_fields(self)
        if self.name == "obstacle_avoidance" and self.obstacle_center is None:
            raise ConfigError("tasks.obstacle_avoidance.obstacle_center: required for this task")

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

    aggregator: Aggregator = "gat"
    """Message-passing layer: gat, gcn, sage, mean, max, sum, or none (no communication)."""
    hidden: int = setting(32, ge=1)
    """Width d of the message-passing embeddings (paper: 32)."""
    layers: int = setting(1, ge=1)
    """Number K of message-passing layers / communication rounds (paper: 1)."""
    dropout: float = setting(0.1, ge=0, lt=1)
    """Dropout on the embedding after each message-passing layer (paper: 0.1)."""
    head_hidden: int = setting(32, ge=1)
    """Width of each hidden layer of the MLP head (paper: 32)."""
    head_layers: int = setting(2, ge=0)
    """Number of hidden layers of the MLP head (paper: 2, ReLU)."""
    activation: Literal["relu", "tanh", "elu"] = "relu"
    """Non-linearity after each message-passing layer (relu, tanh or elu; paper: unstated)."""
    self_loops: bool = True
    """Whether a node also attends to / aggregates its own embedding (paper: unstated)."""
    k: int = setting(5, ge=1)
    """Neighbours per agent in the k-NN graph, recomputed every step (paper: 5)."""
    train_graph: Literal["knn", "complete"] = "knn"
    """Graph of training and validation: knn (the paper) or complete (the authors' code: every
    other agent, plus one (0, 0) edge, independent of positions)."""
    test_graph: Literal["knn", "authors"] = "knn"
    """Graph of evaluation: knn (the paper, decentralised execution of Algorithm 2) or authors
    (k nearest including self, every edge in both directions, plus (0, 0); duplicates count)."""
    test_ties: Literal["index", "topk"] = setting("index", optional=True)
    """How the authors' test graph picks among agents at equal distance: index (a stable sort,
    the lower index first) or topk (torch.topk(largest=False) over ||p_j - p_i|| as the
    authors' code computes them, neighbours and edges in their order); test_graph: authors."""
    n_obs: Literal[6, 7] = 6
    """Observation width [x, y, vx, vy, gx, gy] (fixed by the tasks); 7 with the agent-index
    feature (index_feature)."""
    n_actions: Literal[9] = 9
    """Number of discrete actions (fixed by the tasks)."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.test_ties == "topk" and self.test_graph != "authors":
            raise ConfigError("test_ties: topk is the authors' rule for their test graph; it "
                              f"needs test_graph: authors (got {self.test_graph!r})")


@dataclass(frozen=True)
class TrainConfig:
    """DGQL training hyperparameters (Algorithm 1, paper Table 2)."""

    episodes: int = setting(1000, ge=1)
    """Training episodes T_max (paper: 1000)."""
    n_agents: int = setting(10, ge=2)
    """Training swarm size N_train (paper: 10)."""
    n_agents_range: tuple[int, int] | None = setting(None, ge=2)
    """Scale-aware training: draw N per episode batch uniformly from [lo, hi] (None = fixed)."""
    num_envs: int = setting(10, ge=1)
    """Episodes collected in parallel in one VMAS batch; totals are unchanged (1 = paper)."""
    lr: float = setting(1e-3, gt=0)
    """Adam learning rate (paper: 1e-3)."""
    buffer_capacity: int = setting(1_000_000, ge=1)
    """Replay capacity in whole-swarm transitions (paper: 1e6)."""
    batch_size: int = setting(32, ge=1)
    """Transitions per gradient step (paper: 32)."""
    gamma: float = setting(0.99, ge=0, le=1)
    """Discount factor (paper: 0.99)."""
    target_update: int = setting(200, ge=1)
    """Hard target-network update period, in target_update_unit (paper: 200)."""
    target_update_unit: Literal["grad_steps", "env_steps"] = "grad_steps"
    """What target_update counts: grad_steps (gradient steps, our reading of the paper) or
    env_steps (environment steps of the whole run, one global counter: the authors' code)."""
    eps_start: float = setting(1.0, ge=0, le=1)
    """epsilon_0 of epsilon = max(eps_min, eps_start * exp(-eps_decay * episode)) (paper: 1)."""
    eps_min: float = setting(0.01, ge=0, le=1)
    """epsilon_min (paper: 0.01)."""
    eps_decay: float = setting(1e-3, ge=0)
    """Decay rate lambda per episode (paper: 1e-3)."""
    eps_lag: int = setting(0, ge=0)
    """Episodes the schedule lags: episode e uses epsilon(e - eps_lag), eps_start before (the
    authors' code decays after each episode, so its episodes 0 and 1 both use eps_start: 1)."""
    exploration: Literal["per_agent", "joint"] = "per_agent"
    """epsilon-greedy draw: per_agent (paper) or joint (one draw for the whole swarm)."""
    grad_clip: float | None = setting(None, gt=0)
    """Gradient-norm clipping threshold (None = off, as in the paper)."""
    learning_starts: int = setting(32, ge=1)
    """Transitions in the buffer before the first gradient step (= one batch)."""
    updates_per_step: int = setting(1, ge=1)
    """Gradient steps per collected environment step (paper: 1)."""
    validate_every: int = setting(10, ge=1)
    """Run greedy validation every this many episodes (and after the last)."""
    validation_episodes: int = setting(8, ge=1)
    """Greedy validation episodes per validation round (fixed seeds)."""
    validation_seed: int = setting(900_000, ge=0)
    """Base seed of the validation episodes' start states."""
    checkpoint: Literal["best", "final"] = "best"
    """Weights saved as policy.pt: best (the best validation return, the paper) or final (the
    weights after the last episode, the authors' code)."""
    backend: Literal["pyg", "dense"] = "dense"
    """Forward of the learning step: dense (k-NN gather form, tested equal to PyG) or pyg
    (the PyG layers, the reference; eager only, seed by seed)."""
    compile: bool = True
    """Compile the learning step of every aggregator (gradient step, target and acting
    forwards) with torch inductor: same maths, float rounding differs from eager; needs a
    C++ compiler. With false, the same step runs eagerly."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.n_agents_range is not None:
            lo, hi = self.n_agents_range
            if not lo <= hi:
                raise ConfigError(f"n_agents_range: need 2 <= lo <= hi, got {[lo, hi]}")
        if not self.eps_min <= self.eps_start:
            raise ConfigError("eps_min/eps_start: need 0 <= eps_min <= eps_start <= 1")
        if self.backend == "pyg" and self.compile:
            raise ConfigError("backend: pyg runs eager only; set compile: false")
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

    n_agents: tuple[int, ...] = setting((10, *range(15, 31)), ge=2)
    """Swarm sizes to evaluate (the training size and 15..30)."""
    episodes: int = setting(32, ge=1)
    """Greedy episodes per (task, variant, seed, N), one VMAS batch."""
    seed: int = setting(1_000_000, ge=0)
    """Base seed: episode e at size N of a task starts from the same state for every policy."""
    goal_radius: float = setting(0.1, gt=0)
    """Radius around the goal that counts as 'arrived' (frac_in_goal), metres."""
    distance_threshold: float = setting(0.2, gt=0)
    """Mean goal distance that defines time_to_threshold, metres."""
    record_episodes: int = setting(4, ge=0)
    """Episodes per job whose positions go to positions.parquet (the MCAP holds all)."""
    mcap_episodes: int | None = setting(None, ge=1, optional=True)
    """Episodes per job written to trajectories.mcap (the first ones); null = every episode."""
    batch_blocks: int = setting(128, ge=1)
    """Most blocks (one seed's episodes; a deterministic baseline's one for all seeds) in one
    VMAS batch of an evaluation job; more are played in near-equal batches of at most this
    many. Bounds the memory of a batch (about 7 MB per block at N = 30 and 32 episodes, so
    128 blocks is about 1 GB: docs/PERFORMANCE.md); the values do not depend on it."""
    hit_radius: float = setting(0.3, gt=0)
    """Centre distance to the obstacle (metres) within which an agent-step counts as a hit in
    obstacle_hits: the authors' count (surface distance <= 0.2 with their 0.05 m obstacle)."""
    starts: Literal["suite", "authors"] = setting("suite", optional=True)
    """Start centres of the evaluation episodes: suite (episode e from the seed seed + e) or
    authors (the authors' 8 test centres per task, their environment seed 6967, replayed from
    swarmscale/data/authors_test_starts.csv; episodes <= 8). Both are the same at every N."""

    def __post_init__(self) -> None:
        check_fields(self, "evaluate.")
        if self.starts == "authors":
            from swarmscale.starts import authors_test_episodes

            have = authors_test_episodes()
            if self.episodes > have:
                raise ConfigError(f"evaluate.episodes: starts: authors replays the authors' "
                                  f"{have} test starts per task, got episodes: {self.episodes}")


@dataclass(frozen=True)
class BenchConfig:
    """The cost-benchmark grid and timing protocol (the ``bench:`` config section, Fig. 1)."""

    n_agents: tuple[int, ...] = setting((10, 100, 1000, 10000, 100000), ge=2, optional=True)
    """Swarm sizes N of the n sweep."""
    hidden: tuple[int, ...] = setting((8, 16, 32, 64, 128, 256), ge=1, optional=True)
    """Widths d of the d sweep."""
    k: tuple[int, ...] = setting((1, 2, 4, 8, 16, 32), ge=1, optional=True)
    """Neighbour counts k of the k sweep."""
    layers: tuple[int, ...] = setting((1, 2, 3), ge=1, optional=True)
    """Layer counts K of the K sweep."""
    base_n_agents: int = setting(1000, ge=2, optional=True)
    """Swarm size of the d, k and K sweeps (d, k, K of the base point: the study's model)."""
    tie_head_width: bool = setting(True, optional=True)
    """The MLP head's hidden width follows d (paper: both 32)."""
    decentralised_n: tuple[int, ...] = setting((10, 100, 1000, 10000), ge=2, optional=True)
    """Swarm sizes at which the end-to-end ``act`` (with its O(N^2) sensing) is also timed."""
    max_agents_timed: int = setting(256, ge=1, optional=True)
    """Agents the single-agent ``ego`` measurement cycles over (sampled without replacement)."""
    batch_agents: int = setting(4096, ge=1, optional=True)
    """Agents of one ``ego_batch`` call (sampled with replacement, so the same for every N)."""
    min_run_time: float = setting(0.05, gt=0, optional=True)
    """Seconds of measurement per case, round and clock (``blocked_autorange``)."""
    max_run_time: float = setting(10.0, gt=0, optional=True)
    """Seconds of measurement at most per case for calls slower than ``min_run_time``."""
    min_repeats: int = setting(3, ge=1, optional=True)
    """Calls per case, over all rounds, for calls slower than ``min_run_time`` (budget allowing)."""
    rounds: int = setting(5, ge=1, optional=True)
    """Interleaved measurement rounds over the whole grid (times are pooled)."""
    warmup: int = setting(2, ge=0, optional=True)
    """Untimed calls per case before the first round."""
    devices: tuple[Literal["cpu", "cuda"], ...] = setting(("cpu", "cuda"), optional=True)
    """Devices to time; cuda is skipped when unavailable."""
    seed: int = setting(0, ge=0, optional=True)
    """Seed of the weights, positions, observations and agent samples."""

    def __post_init__(self) -> None:
        check_fields(self, "bench.")

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any] | None) -> BenchConfig:
        """Build from the ``bench:`` section, rejecting unknown keys by name."""
        return _from_section(cls, raw, "bench")


@dataclass(frozen=True)
class ReportConfig:
    """Statistics and figures of the report (the ``report:`` config section)."""

    seed: int = setting(20251101, ge=0)
    """Bootstrap seed: the report is bit-identical on rerun."""
    n_boot: int = setting(2000, ge=1)
    """Bootstrap resamples."""
    kde_sizes: tuple[int, ...] = setting((15, 20, 25, 29), ge=2)
    """Swarm sizes of Fig. 6 (paper: 15, 20, 25, 29); sizes of evaluate.n_agents."""
    trajectory_sizes: tuple[int, ...] = setting((15, 20, 26, 29), ge=2)
    """Swarm sizes of Fig. 7 (paper: 15, 20, 26, 29); sizes of evaluate.n_agents."""
    claims: str = setting("config/claims.yaml", min_length=1)
    """Path of the paper's claims as statistical tests (relative to the working directory)."""
    nested_seeds: tuple[int, ...] | None = setting(None, ge=0, optional=True)
    """Seeds of a study nested in this one (the paper's 8): the claims table adds its verdicts."""
    nested_episodes: int | None = setting(None, ge=1, optional=True)
    """Evaluation episodes of that nested study (its first ones); null = all of this study's."""

    def __post_init__(self) -> None:
        check_fields(self, "report.")

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any] | None) -> ReportConfig:
        """Build from the ``report:`` section, rejecting unknown keys by name."""
        return _from_section(cls, raw, "report")


def _from_section(cls: type, raw: Mapping[str, Any] | None, section: str) -> Any:
    """``cls(**raw)``, naming unknown keys of the YAML section ``section``."""
    raw = dict(raw or {})
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ConfigError(f"{section}: unknown key(s) {unknown}; expected some of {sorted(known)}")
    return cls(**raw)


@dataclass(frozen=True)
class StudySection:
    """Which tasks, seeds, variants and baselines the study runs (the ``study:`` section)."""

    tasks: tuple[TaskName, ...]
    """Tasks in the study (the two VMAS tasks of Section 5.1)."""
    seeds: tuple[int, ...] = setting(ge=0)
    """Training seeds of the main variants."""
    variants: tuple[str, ...] = setting(pattern=NAME)
    """Main variants: trained with every seed, evaluated at every N (the paper: dgql)."""
    baselines: tuple[Baseline, ...] = setting((), min_items=0)
    """Non-learned policies evaluated on the same episodes."""

    def __post_init__(self) -> None:
        check_fields(self, "study.")


AUTHORS_MODEL: dict[str, Any] = {"aggregator": "gat", "layers": 1, "self_loops": False,
                                 "activation": "tanh", "head_layers": 1, "n_obs": 7}
"""The :class:`ModelConfig` values of the authors' network (conv1 = GATConv without added
self-loops, tanh, lin1, ReLU, lin2; 6 observation values and the agent index); its head is
as wide as its GAT layer (lin1 = Linear(hidden, hidden))."""


def authors_model_mismatches(model: ModelConfig) -> list[str]:
    """Where ``model`` is not the authors' architecture, one ``key: ...`` line each."""
    out = [f"model.{key}: the authors' network has {want!r}, this config {getattr(model, key)!r}"
           for key, want in AUTHORS_MODEL.items() if getattr(model, key) != want]
    if model.head_hidden != model.hidden:
        out.append(f"model.head_hidden: the authors' lin1 is Linear(hidden, hidden), so "
                   f"head_hidden must equal hidden ({model.hidden}), got {model.head_hidden}")
    return out


AUTHORS_FILES: dict[str, str] = {
    "go_to_position": "experiment_GoTo-seed_{seed}.pth",
    "obstacle_avoidance": "experiment_ObstacleAvoidance-seed_{seed}.pth",
}
"""File name of the authors' published policy of each task (``{seed}``: the training seed)."""


@dataclass(frozen=True)
class ImportsSection:
    """Main variants whose policies are read from files, not trained (the ``imports:`` section)."""

    variants: tuple[str, ...] = setting((), min_items=0, pattern=NAME)
    """Main variants (of study.variants) whose policy of each task and seed is imported from a
    file in dir (rule import_policy) instead of trained; they have no training curve."""
    dir: str | None = setting(None, min_length=1)
    """Directory of the files (absolute, or relative to the working directory); the DAG needs it
    when variants is not empty: --config imports="{dir: DIR}" names it on the command line."""
    format: Literal["authors"] = "authors"
    """Layout of the files: authors (the state dict of the authors' public code, conv1 = GATConv,
    lin1, lin2; swarmscale.policy.authors maps it onto the study's model)."""
    files: dict[str, str] | None = None
    """File name per task, {seed} standing for the training seed; null = the authors' names
    (experiment_GoTo-seed_{seed}.pth, experiment_ObstacleAvoidance-seed_{seed}.pth)."""

    def __post_init__(self) -> None:
        check_fields(self, "imports.")
        for task, name in (self.files or {}).items():
            if task not in TASKS:
                raise ConfigError(f"imports.files: unknown task {task!r}; expected some of "
                                  f"{TASKS}")
            if "{seed}" not in name or name.replace("{seed}", "").count("{"):
                raise ConfigError(f"imports.files.{task}: a file name with one {{seed}} "
                                  f"placeholder and no other braces, got {name!r}")

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any] | None) -> ImportsSection:
        """Build from the ``imports:`` section (absent: nothing imported), naming unknown keys."""
        return _from_section(cls, raw, "imports")

    def file_name(self, task: str, seed: int) -> str:
        """The file of one task and seed, relative to :attr:`dir`."""
        names = AUTHORS_FILES if self.files is None else self.files
        if task not in names:
            raise ConfigError(f"imports.files: no file name for task {task!r}")
        return names[task].replace("{seed}", str(int(seed)))


@dataclass(frozen=True)
class AblationsSection:
    """Ablation variants' seeds and the groups compared (the ``ablations:`` section)."""

    seeds: tuple[int, ...] = setting(ge=0)
    """Training seeds of ablation variants (main variants reuse their study seeds)."""
    groups: dict[str, tuple[str, ...]] = setting(pattern=NAME)
    """Group name -> variants compared in that group's report section."""
    run: tuple[str, ...] = setting(min_items=0)
    """Groups in the DAG (a subset of groups)."""

    def __post_init__(self) -> None:
        check_fields(self, "ablations.")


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

    def identity(self) -> dict[str, Any]:
        """The run-identity columns of every row this run writes (training curves, evaluations).

        A baseline has no message passing: its aggregator is ``none``.
        """
        return {
            "task": self.task.name,
            "variant": self.variant,
            "seed": int(self.seed),
            "k": int(self.model.k),
            "layers": int(self.model.layers),
            "aggregator": "none" if self.variant in BASELINES else self.model.aggregator,
            "n_train": int(self.train.n_agents),
        }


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
    bench: BenchConfig = field(default_factory=BenchConfig)
    """Cost-microbenchmark grid and timing protocol (Fig. 1)."""
    report: ReportConfig = field(default_factory=ReportConfig)
    """Statistics and figure settings of the report."""
    results: str = setting("results", min_length=1)
    """Directory every output of the DAG is written under (a profile can move it)."""
    imports: ImportsSection = field(default_factory=ImportsSection)
    """Main variants whose policies are imported from files instead of trained."""

    @classmethod
    def from_dict(cls, cfg: Mapping[str, Any]) -> StudyConfig:
        """Build from a schema-valid config dict, raising :class:`ConfigError` on bad values."""
        study = StudySection(**_section(cfg, "study"))
        ablations = _section(cfg, "ablations")
        ablations = AblationsSection(**{"run": list(ablations.get("groups", {})), **ablations})
        env = dict(_section(cfg, "env"))
        task_configs = {}
        for name in study.tasks:
            if name not in cfg["tasks"]:
                raise ConfigError(f"tasks.{name}: study.tasks names it but it has no section")
            task_configs[name] = TaskConfig(name=name, **env, **cfg["tasks"][name])
        overrides = {name: dict(v or {}) for name, v in cfg["variants"].items()}
        for name in overrides:
            if name in BASELINES:
                raise ConfigError(f"variants.{name}: the name is reserved for a baseline")
        for g in ablations.run:
            if g not in ablations.groups:
                raise ConfigError(
                    f"ablations.run: unknown ablation group {g!r}; define it in groups"
                )
        groups = {g: ablations.groups[g] for g in ablations.run}
        for where, names in [("study.variants", study.variants)] + [
            (f"ablations.groups.{g}", v) for g, v in groups.items()
        ]:
            for name in names:
                if name not in overrides:
                    raise ConfigError(f"{where}: unknown variant {name!r}; define it in variants")
        self = cls(
            tasks=study.tasks,
            seeds=study.seeds,
            variants=study.variants,
            baselines=study.baselines,
            ablation_seeds=ablations.seeds,
            ablation_groups=groups,
            variant_overrides=overrides,
            task_configs=task_configs,
            model=ModelConfig(**cfg["model"]),
            train=TrainConfig(**cfg["train"]),
            evaluate=EvalConfig(**cfg["evaluate"]),
            bench=BenchConfig.from_dict(cfg.get("bench")),
            report=ReportConfig.from_dict(cfg.get("report")),
            results=str(cfg.get("results", "results")),
            imports=ImportsSection.from_dict(cfg.get("imports")),
        )
        for name in self.imports.variants:
            if name not in self.variants:
                raise ConfigError(f"imports.variants: {name!r} is not a main variant; imported "
                                  "policies replace the training of study.variants "
                                  f"{self.variants}")
        for task in self.tasks:
            self.imports.file_name(task, 0)  # every task of the study has a file name
        for name in self.imports.variants:  # the files' layout must fit the variant's model
            bad = authors_model_mismatches(self.resolve(name)[0])
            if bad:
                raise ConfigError(f"imports: variant {name!r} reads the authors' layout, but\n  "
                                  + "\n  ".join(bad) + "\n(config/published_policies.yaml "
                                  "sets their network)")
        for name in overrides:  # resolve every variant once so bad overrides fail now
            self.resolve(name)
            for task in self.tasks:
                self.run(task, name, 0)
        self._check_seed_ranges()
        self._check_nested()
        return self

    def _check_nested(self) -> None:
        """A nested study must lie inside this one: its seeds and its first episodes."""
        rep = self.report
        if rep.nested_seeds is not None:
            extra = sorted(set(rep.nested_seeds) - set(self.seeds))
            if extra:
                raise ConfigError(f"report.nested_seeds: {extra} are not in study.seeds "
                                  f"{list(self.seeds)}; a nested study uses this study's seeds")
        if rep.nested_episodes is not None and rep.nested_episodes > self.evaluate.episodes:
            raise ConfigError(f"report.nested_episodes: {rep.nested_episodes} is more than "
                              f"evaluate.episodes ({self.evaluate.episodes})")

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
        """Apply a variant's model and train overrides to the default configs.

        The answer is computed once per variant and kept (both configs are frozen): the
        workflow asks it for every job of the DAG, thousands of times at parse time.
        """
        cache = self.__dict__.setdefault("_resolved", {})  # not a field: eq and repr ignore it
        if variant not in cache:
            cache[variant] = self._resolve(variant)
        return cache[variant]

    def _resolve(self, variant: str) -> tuple[ModelConfig, TrainConfig]:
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

    def policy_jobs(self) -> list[tuple[str, str, int]]:
        """Every (task, variant, seed) with a policy: main variants x seeds, ablations x theirs.

        Ablation variants that change nothing for a task (:meth:`applies`) are left out there.
        A policy is trained (:meth:`train_jobs`) or imported (:meth:`is_imported`).
        """
        jobs = [(t, v, s) for t in self.tasks for v in self.variants for s in self.seeds]
        jobs += [
            (t, v, s) for t in self.tasks for v in self.ablation_variants
            for s in self.ablation_seeds if self.applies(t, v)
        ]
        return jobs

    def train_jobs(self) -> list[tuple[str, str, int]]:
        """Every (task, variant, seed) to train: :meth:`policy_jobs` less the imported ones."""
        return [(t, v, s) for t, v, s in self.policy_jobs() if not self.is_imported(v)]

    def is_imported(self, variant: str) -> bool:
        """Whether a variant's policies are imported from files (``imports.variants``)."""
        return variant in self.imports.variants

    def import_source(self, task: str, seed: int) -> Path:
        """The file an imported policy of ``task`` and ``seed`` is read from."""
        if self.imports.dir is None:
            raise ConfigError("imports.dir: not set; no policy is imported")
        return Path(self.imports.dir) / self.imports.file_name(task, seed)

    def check_imports(self) -> None:
        """Fail naming every policy file of an imported variant that does not exist.

        Called when the DAG is parsed and by ``swarmscale validate``, before any job runs.

        Raises:
            ConfigError: Listing the missing files (and the directory, if it is missing).
        """
        if not self.imports.variants:
            return
        if self.imports.dir is None:
            raise ConfigError(f"imports.dir: required for the imported variant(s) "
                              f"{list(self.imports.variants)}: the directory of their policy "
                              'files (--config imports="{dir: DIR}")')
        where = Path(self.imports.dir)
        if not where.is_dir():
            raise ConfigError(f"imports.dir: {where} is not a directory (the policy files of "
                              f"{list(self.imports.variants)})")
        missing = [str(self.import_source(t, s)) for t, v, s in self.policy_jobs()
                   if self.is_imported(v) and not self.import_source(t, s).is_file()]
        if missing:
            raise ConfigError(f"imports: {len(missing)} policy file(s) missing in {where}: "
                              + ", ".join(missing))

    def eval_jobs(self) -> list[tuple[str, str, int, int]]:
        """Every (task, variant, seed, N) to evaluate, baselines included (with main seeds)."""
        jobs = [(t, v, s, n) for (t, v, s) in self.policy_jobs() for n in self.evaluate.n_agents]
        jobs += [
            (t, b, s, n) for t in self.tasks for b in self.baselines for s in self.seeds
            for n in self.evaluate.n_agents
        ]
        return jobs


def _section(cfg: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    """The section ``name`` of a config dict; a missing one is named."""
    if not isinstance(cfg.get(name), Mapping):
        raise ConfigError(f"{name}: missing section (a mapping)")
    return cfg[name]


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


# --- the JSON Schema, written from the dataclasses -------------------------

SCHEMA_HEADER = (
    "# JSON Schema (draft 2020-12) of config/config.yaml, validated by workflow/rules/common.smk\n"
    "# (snakemake.utils.validate) and by the CLI. GENERATED from the dataclasses in\n"
    "# src/swarmscale/config.py by `make schema`; do not edit (a test compares the two).\n"
)
"""Comment lines at the top of the written schema file."""


def _env_key(f: dataclasses.Field) -> bool:
    return bool(f.metadata.get("env"))


def _task_key(f: dataclasses.Field) -> bool:
    return f.name != "name" and not f.metadata.get("env")


def _task_schema(task: str) -> dict[str, Any]:
    """The ``tasks.<task>`` section: the task keys; obstacle keys required only with one."""
    obstacle = task == "obstacle_avoidance"

    def required(f: dataclasses.Field) -> bool:
        return not f.metadata.get("optional") and (obstacle or not f.metadata.get("obstacle"))

    return object_schema(TaskConfig, keep=_task_key, required=required,
                         description=f"The {task} task (keys of TaskConfig).")


def _refs(section: str, cls: type, keep: Any = None) -> dict[str, dict[str, str]]:
    """``{field: {"$ref": ...}}`` to the schemas of ``cls``'s fields under ``section``."""
    return {f.name: {"$ref": f"#/properties/{section}/properties/{f.name}"}
            for f in dataclasses.fields(cls) if keep is None or keep(f)}


def _variants_schema() -> dict[str, Any]:
    """``variants:`` name -> flat overrides of model, train and task keys (and ``tasks:``)."""
    task_refs = _refs("tasks/properties/obstacle_avoidance", TaskConfig, _task_key)
    per_task = {
        "type": "object", "additionalProperties": False,
        "description": "Per-task overrides of task keys (they win over the flat ones).",
        "properties": {t: {"type": "object", "additionalProperties": False,
                           "properties": task_refs} for t in TASKS},
    }
    overrides = {**_refs("model", ModelConfig), **_refs("train", TrainConfig),
                 **_refs("env", TaskConfig, _env_key), **task_refs, "tasks": per_task}
    return {
        "type": "object", "minProperties": 1,
        "description": "Variant name -> flat overrides of model, train and task keys.",
        "propertyNames": {"pattern": f"^{NAME}$"},
        "additionalProperties": {"type": ["object", "null"], "additionalProperties": False,
                                 "properties": overrides},
    }


OPTIONAL_SECTIONS = ("imports",)
"""Sections a config may leave out (their dataclass defaults apply)."""


def schema_from_dataclasses() -> dict[str, Any]:
    """The JSON Schema of a study config, from the dataclasses' fields and metadata.

    Every section rejects unknown keys; every key not marked ``optional`` is
    required; variants reference the model, train, env and task key schemas.
    """
    sections = {
        "results": property_schemas(StudyConfig, keep=lambda f: f.name == "results")["results"],
        "study": object_schema(StudySection),
        "env": object_schema(TaskConfig, keep=_env_key,
                             description="Physics and episode settings shared by both tasks."),
        "tasks": {"type": "object", "additionalProperties": False,
                  "description": "Task name -> its geometry and reward (TaskConfig).",
                  "properties": {t: _task_schema(t) for t in TASKS}},
        "model": object_schema(ModelConfig),
        "train": object_schema(TrainConfig),
        "evaluate": object_schema(EvalConfig),
        "variants": _variants_schema(),
        "ablations": object_schema(AblationsSection),
        "bench": object_schema(BenchConfig),
        "report": object_schema(ReportConfig),
        "imports": object_schema(ImportsSection),
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "swarmscale study configuration",
        "description": "Every key is documented in config/config.yaml and src/swarmscale/"
                       "config.py. additionalProperties is false everywhere, so a misspelled "
                       "key fails validation naming it.",
        "type": "object", "additionalProperties": False,
        "required": [s for s in sections if s not in OPTIONAL_SECTIONS],
        "properties": sections,
    }


class _NoAliasDumper(yaml.SafeDumper):
    """Writes repeated sub-schemas out in full (no ``&id001`` anchors)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def schema_yaml() -> str:
    """:func:`schema_from_dataclasses` as the text of ``schemas/config.schema.yaml``."""
    body = yaml.dump(schema_from_dataclasses(), Dumper=_NoAliasDumper, sort_keys=False,
                     width=100, allow_unicode=True)
    return SCHEMA_HEADER + body


def write_schema(path: str | Path | None = None) -> Path:
    """Write :func:`schema_yaml` to ``path`` (default: the packaged schema file)."""
    path = Path(path) if path is not None else schema_path()
    path.write_text(schema_yaml())
    return path
