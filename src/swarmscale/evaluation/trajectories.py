"""Evaluation trajectories as MCAP files, written with the official Foxglove SDK.

One file per evaluation job (task, variant, seed, N) holds all its episodes.
Messages are the SDK's own ``foxglove.*`` types, protobuf-encoded with the
schemas the SDK embeds, so the Foxglove app renders them without any schema
of ours, and any MCAP reader with protobuf support decodes them
(``mcap`` + ``mcap-protobuf-support``; :func:`read_episode` does).

Channels:

``/scene`` (``foxglove.SceneUpdate``)
    One message per step of every episode, frame ``world`` (metres, z = 0):
    entity ``agents`` (one sphere per agent, diameter 2 agent_radius, one
    colour per agent). The message at step 0 of an episode first deletes
    everything on the topic and then adds the static entities ``goal`` (flat
    black cylinder of ``evaluate.goal_radius``), ``obstacle`` (red cylinder of
    radius R; only tasks with an obstacle) and ``trails`` (one line strip per
    agent with the episode's whole path).
``/state`` (``foxglove.PosesInFrame``)
    One message per step of every episode: one pose per agent, in agent
    order, positions rounded to 1e-6 m, for machine reading
    (:func:`read_episode`). Metrics come from Parquet, never from here.

Time: ``log_time`` and the messages' timestamps are simulation time in
nanoseconds. Episodes are laid end to end on one timeline: episode ``e`` step
``t`` is at ``(e * (T + 1 + EPISODE_GAP_STEPS) + t) * dt`` seconds
(:func:`episode_time_ns`), so playing the file in Foxglove shows the episodes
one after another, and ``(episode, step)`` is recovered from the time alone
(:func:`episode_step`).

An MCAP metadata record named ``swarmscale`` carries the job identity, the
resolved run and evaluation config (JSON), the episode seeds, the time layout
and package versions. Nothing in a file depends on the wall clock: the same
trajectories give the same bytes. The file is written to a temporary sibling
and renamed, so a killed job leaves no file under the final name.

Writing is two steps. :meth:`Recording.of` builds every message with the SDK's
message classes and encodes it with the SDK's own ``encode()``; almost all of a
file's cost is building those Python objects (several per agent and step), the
encoding is a few percent of it. :func:`write_recording` then logs the
encoded bytes on raw ``protobuf`` channels that carry the SDK's schemas
(``foxglove.Channel``), which gives the very bytes that logging the message
objects on the SDK's typed channels gives, without converting every object a
second time. One recording can be written to several files (the greedy
baseline's, identical for every seed but for the metadata record) at the cost
of the compression alone.
"""

from __future__ import annotations

import colorsys
import dataclasses
import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import foxglove
import numpy as np
import pandas as pd
from foxglove.mcap import MCAPWriteOptions
from foxglove.messages import (
    Color,
    CylinderPrimitive,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    PosesInFrame,
    Quaternion,
    SceneEntity,
    SceneEntityDeletion,
    SceneEntityDeletionType,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    Vector3,
)
from mcap.reader import make_reader

from swarmscale.tables import atomic_path, package_versions

if TYPE_CHECKING:
    from swarmscale.config import TaskConfig

__all__ = [
    "EPISODE_GAP_STEPS",
    "SCENE_TOPIC",
    "STATE_TOPIC",
    "FRAME",
    "METADATA_NAME",
    "Scene",
    "episode_time_ns",
    "episode_step",
    "checked_positions",
    "scene_messages",
    "Recording",
    "write_recording",
    "write_trajectories",
    "read_metadata",
    "read_episode",
]

EPISODE_GAP_STEPS = 10
"""Empty steps between two episodes on the file's timeline."""

SCENE_TOPIC = "/scene"
STATE_TOPIC = "/state"
FRAME = "world"
METADATA_NAME = "swarmscale"

_IDENTITY = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)


@dataclasses.dataclass(frozen=True)
class Scene:
    """What a trajectory is drawn in: the clock and the task's static geometry.

    The MCAP writer (:func:`write_trajectories`) and the live viewer
    (:func:`swarmscale.evaluation.viewer.stream`) take the same scene, built
    from the evaluated task by :meth:`of`.
    """

    dt: float
    """Simulation step in seconds (the timeline's unit)."""
    agent_radius: float
    """Agent disc radius in metres; agents are spheres of diameter 2 agent_radius."""
    goal: tuple[float, float]
    """Goal position in metres."""
    goal_radius: float
    """Radius of the drawn goal disc in metres (``evaluate.goal_radius``)."""
    obstacle_center: tuple[float, float] | None
    """Obstacle centre in metres, or None for a task without obstacle."""
    obstacle_radius: float
    """Obstacle radius R in metres (drawn only with an obstacle centre)."""

    @classmethod
    def of(cls, task: TaskConfig, goal_radius: float) -> Scene:
        """The scene of a resolved task, with the goal drawn at ``goal_radius``."""
        return cls(
            dt=task.dt, agent_radius=task.agent_radius, goal=tuple(task.goal),
            goal_radius=goal_radius,
            obstacle_center=None if task.obstacle_center is None else tuple(task.obstacle_center),
            obstacle_radius=task.obstacle_radius,
        )


def episode_time_ns(episode: int, step: int, steps: int, dt: float) -> int:
    """Position of (episode, step) on the file's timeline, in nanoseconds."""
    slot = episode * (steps + 1 + EPISODE_GAP_STEPS) + step
    return int(round(slot * dt * 1e9))


def episode_step(log_time_ns: int, steps: int, dt: float) -> tuple[int, int]:
    """Inverse of :func:`episode_time_ns`: the (episode, step) logged at a time."""
    slot = int(round(log_time_ns / (dt * 1e9)))
    return divmod(slot, steps + 1 + EPISODE_GAP_STEPS)


def _stamp(ns: int) -> Timestamp:
    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _pose(x: float, y: float, z: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=_IDENTITY)


def _agent_color(i: int, n: int, alpha: float = 1.0) -> Color:
    """A distinct colour per agent (evenly spaced hues)."""
    r, g, b = colorsys.hsv_to_rgb(i / max(n, 1), 0.75, 0.9)
    return Color(r=round(r, 3), g=round(g, 3), b=round(b, 3), a=alpha)


def _cylinder(x: float, y: float, radius: float, height: float, color: Color
              ) -> CylinderPrimitive:
    return CylinderPrimitive(pose=_pose(x, y, height / 2),
                             size=Vector3(x=2 * radius, y=2 * radius, z=height),
                             bottom_scale=1.0, top_scale=1.0, color=color)


def _static_entities(
    stamp: Timestamp, xs: list[list[float]], ys: list[list[float]], trail_colors: list[Color],
    scene: Scene,
) -> list[SceneEntity]:
    """Goal, obstacle and trail entities of one episode (xs, ys: [step][agent])."""
    goal, centre = scene.goal, scene.obstacle_center
    entities = [SceneEntity(timestamp=stamp, frame_id=FRAME, id="goal", cylinders=[
        _cylinder(goal[0], goal[1], scene.goal_radius, 0.005,
                  Color(r=0.0, g=0.0, b=0.0, a=0.8))])]
    if centre is not None:  # as tall as an agent
        entities.append(SceneEntity(timestamp=stamp, frame_id=FRAME, id="obstacle", cylinders=[
            _cylinder(centre[0], centre[1], scene.obstacle_radius, 2 * scene.agent_radius,
                      Color(r=0.85, g=0.1, b=0.1, a=0.9))]))
    n, steps = len(xs[0]), len(xs)
    lines = [
        LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_pose(0.0, 0.0),
                      thickness=0.01, scale_invariant=False, color=trail_colors[i],
                      points=[Point3(x=xs[s][i], y=ys[s][i], z=0.0) for s in range(steps)])
        for i in range(n)
    ]
    entities.append(SceneEntity(timestamp=stamp, frame_id=FRAME, id="trails", lines=lines))
    return entities


def scene_messages(
    positions: np.ndarray, scene: Scene
) -> Iterator[tuple[int, SceneUpdate, PosesInFrame]]:
    """Every step's messages, in timeline order: ``(log_time_ns, scene, state)``.

    The one place the scene is drawn: :func:`write_trajectories` records these
    messages and :mod:`swarmscale.evaluation.viewer` streams them live.

    Shapes:
        positions: (T + 1, B, N, 2), already validated and rounded
    """
    steps, episodes, n = positions.shape[0] - 1, positions.shape[1], positions.shape[2]
    diameter = 2 * scene.agent_radius
    size = Vector3(x=diameter, y=diameter, z=diameter)
    colors = [_agent_color(i, n) for i in range(n)]
    trail_colors = [_agent_color(i, n, 0.5) for i in range(n)]
    for e in range(episodes):
        xs, ys = positions[:, e, :, 0].tolist(), positions[:, e, :, 1].tolist()
        for t in range(steps + 1):
            ns = episode_time_ns(e, t, steps, scene.dt)
            stamp = _stamp(ns)
            # the SDK objects are most of a file's cost: built inline, not through _pose
            poses = [Pose(position=Vector3(x=x, y=y, z=0.0), orientation=_IDENTITY)
                     for x, y in zip(xs[t], ys[t], strict=True)]
            agents = SceneEntity(timestamp=stamp, frame_id=FRAME, id="agents", spheres=[
                SpherePrimitive(pose=p, size=size, color=c)
                for p, c in zip(poses, colors, strict=True)])
            if t == 0:  # a new episode: clear the last one, draw its static scene
                update = SceneUpdate(
                    deletions=[SceneEntityDeletion(
                        timestamp=stamp, type=SceneEntityDeletionType.All, id="")],
                    entities=[agents, *_static_entities(stamp, xs, ys, trail_colors, scene)])
            else:
                update = SceneUpdate(entities=[agents])
            yield ns, update, PosesInFrame(timestamp=stamp, frame_id=FRAME, poses=poses)


def checked_positions(positions: np.ndarray) -> np.ndarray:
    """Positions (T + 1, B, N, 2) as float64 rounded to 1e-6 m, after checking them.

    Raises:
        ValueError: On a bad shape or non-finite values.
    """
    pos = np.round(np.asarray(positions, dtype=np.float64), 6)
    if pos.ndim != 4 or pos.shape[-1] != 2:
        raise ValueError(f"positions: expected (T + 1, B, N, 2), got {pos.shape}")
    if not np.isfinite(pos).all():
        raise ValueError("positions: non-finite values cannot be written")
    return pos


@dataclasses.dataclass(frozen=True)
class Recording:
    """Every message of one batch of episodes, encoded once, ready for any number of files.

    Build it with :meth:`of`; :func:`write_recording` writes it.
    """

    steps: int
    """Steps T per episode (the messages cover steps 0..T)."""
    episodes: int
    """Episodes B, laid end to end on the timeline."""
    n_agents: int
    """Agents N per episode."""
    dt: float
    """Simulation step in seconds (the timeline's unit)."""
    messages: tuple[tuple[int, bytes, bytes], ...]
    """``(log_time_ns, /scene bytes, /state bytes)`` per step, in timeline order."""

    @classmethod
    def of(cls, positions: np.ndarray, scene: Scene) -> Recording:
        """Build and encode the messages of :func:`scene_messages` for ``positions``.

        Shapes:
            positions: (T + 1, B, N, 2)

        Raises:
            ValueError: On a bad shape or non-finite positions.
        """
        pos = checked_positions(positions)
        messages = tuple((ns, update.encode(), poses.encode())
                         for ns, update, poses in scene_messages(pos, scene))
        return cls(steps=pos.shape[0] - 1, episodes=pos.shape[1], n_agents=pos.shape[2],
                   dt=scene.dt, messages=messages)


def write_recording(path: str | Path, recording: Recording, *,
                    metadata: Mapping[str, Any]) -> Path:
    """Write an encoded recording to an MCAP file, atomically.

    The channels are raw ``protobuf`` channels with the SDK's own schemas of
    ``foxglove.SceneUpdate`` and ``foxglove.PosesInFrame``; the file is the
    one the SDK's typed channels write for the same messages, byte for byte
    (``tests/evaluation/test_trajectories.py``).

    Args:
        path: Destination ``.mcap`` file.
        recording: The encoded messages (:meth:`Recording.of`).
        metadata: JSON-serialisable values for the ``swarmscale`` metadata record
            (package versions and the time layout are added).

    Returns:
        The destination path.
    """
    from foxglove.messages import PosesInFrame, SceneUpdate

    path = Path(path)
    meta = {k: v if isinstance(v, str) else json.dumps(v, sort_keys=True) for k, v in
            metadata.items()}
    meta["versions"] = json.dumps(package_versions(), sort_keys=True)
    meta["time_layout"] = json.dumps({
        "log_time_ns": "(episode * (T + 1 + gap) + step) * dt * 1e9",
        "T": recording.steps, "gap": EPISODE_GAP_STEPS, "dt": recording.dt,
        "episodes": recording.episodes, "n_agents": recording.n_agents,
    })
    # a context of its own: the file gets exactly these channels, whatever else logs
    ctx = foxglove.Context()
    options = MCAPWriteOptions(profile="", compression_threads=0)  # single-threaded: same bytes
    with atomic_path(path) as tmp:
        writer = foxglove.open_mcap(tmp, allow_overwrite=True, context=ctx,
                                    writer_options=options)
        try:
            scene_ch = foxglove.Channel(SCENE_TOPIC, schema=SceneUpdate.get_schema(),
                                        message_encoding="protobuf", context=ctx)
            state_ch = foxglove.Channel(STATE_TOPIC, schema=PosesInFrame.get_schema(),
                                        message_encoding="protobuf", context=ctx)
            writer.write_metadata(METADATA_NAME, meta)
            for ns, update, poses in recording.messages:
                scene_ch.log(update, log_time=ns)
                state_ch.log(poses, log_time=ns)
        finally:
            writer.close()
    return path


def write_trajectories(
    path: str | Path,
    positions: np.ndarray,
    scene: Scene,
    *,
    metadata: Mapping[str, Any],
) -> Path:
    """Write all episodes of one evaluation job to an MCAP file, atomically.

    :meth:`Recording.of` then :func:`write_recording`.

    Args:
        path: Destination ``.mcap`` file.
        positions: Agent centres of every episode, start state included.
        scene: The clock and the static geometry the agents are drawn in.
        metadata: JSON-serialisable values for the ``swarmscale`` metadata record
            (package versions and the time layout are added).

    Shapes:
        positions: (T + 1, B, N, 2)

    Returns:
        The destination path.

    Raises:
        ValueError: On a bad shape or non-finite positions (nothing written).
    """
    return write_recording(path, Recording.of(positions, scene), metadata=metadata)


def _reader(fh):
    from mcap_protobuf.decoder import DecoderFactory

    return make_reader(fh, decoder_factories=[DecoderFactory()])


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The ``swarmscale`` metadata record of an MCAP file, JSON values decoded."""
    with Path(path).open("rb") as fh:
        for record in make_reader(fh).iter_metadata():
            if record.name == METADATA_NAME:
                out = {}
                for key, value in record.metadata.items():
                    try:
                        out[key] = json.loads(value)
                    except json.JSONDecodeError:
                        out[key] = value
                return out
    raise ValueError(f"{path}: no '{METADATA_NAME}' metadata record")


def read_episode(path: str | Path, episode: int) -> pd.DataFrame:
    """Positions of one episode, decoded from the ``/state`` channel.

    Returns:
        One row per (step, agent): columns ``step`` (int), ``t`` (s), ``agent``
        (int), ``x``, ``y`` (m, rounded to 1e-6), sorted by step then agent.

    Raises:
        ValueError: If the file holds no such episode.
    """
    layout = read_metadata(path)["time_layout"]
    steps, dt = int(layout["T"]), float(layout["dt"])
    rows: list[tuple[int, float, int, float, float]] = []
    with Path(path).open("rb") as fh:
        for _, _, message, decoded in _reader(fh).iter_decoded_messages(topics=[STATE_TOPIC]):
            e, t = episode_step(message.log_time, steps, dt)
            if e != episode:
                continue
            for i, pose in enumerate(decoded.poses):
                rows.append((t, round(t * dt, 9), i, pose.position.x, pose.position.y))
    if not rows:
        raise ValueError(f"{path}: no episode {episode} on {STATE_TOPIC}")
    df = pd.DataFrame(rows, columns=["step", "t", "agent", "x", "y"])
    return df.sort_values(["step", "agent"], kind="stable").reset_index(drop=True)
