"""Evaluation trajectories as MCAP files that Foxglove renders.

One file per evaluation job (task, variant, seed, N) holds all its episodes.

Channels (JSON messages, ``message_encoding="json"``, schemas ``jsonschema``):

``/scene`` (schema ``foxglove.SceneUpdate``)
    One message per step of every episode, frame ``world`` (metres, z = 0):
    entity ``agents`` (one sphere per agent, diameter 2 agent_radius). The
    message at step 0 of an episode first deletes everything on the topic and
    then adds the static entities ``goal`` (flat black cylinder of
    ``evaluate.goal_radius``), ``obstacle`` (red cylinder of radius R; only
    tasks with an obstacle) and ``trails`` (one line strip per agent with the
    episode's whole path).
``/state`` (schema ``swarmscale.AgentState``)
    One message per step of every episode: ``{episode, step, t, x: [...],
    y: [...]}`` with positions rounded to 1e-6 m, for machine reading
    (:func:`read_episode`). Metrics come from Parquet, never from here.

Time: ``log_time = publish_time`` is simulation time in nanoseconds. Episodes
are laid end to end on one timeline: episode ``e`` step ``t`` is at
``(e * (T + 1 + EPISODE_GAP_STEPS) + t) * dt`` seconds, so playing the file in
Foxglove shows the episodes one after another.

An MCAP metadata record named ``swarmscale`` carries the job identity, the
resolved run and evaluation config (JSON), the episode seeds, the time layout
and package versions. The file is written to a temporary sibling and renamed,
so a killed job leaves no file under the final name.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from mcap.reader import make_reader
from mcap.writer import Writer

from swarmscale.io import package_versions

EPISODE_GAP_STEPS = 10
"""Empty steps between two episodes on the file's timeline."""

SCENE_TOPIC = "/scene"
STATE_TOPIC = "/state"
FRAME = "world"
METADATA_NAME = "swarmscale"

# --- Foxglove SceneUpdate JSON schema --------------------------------------
# A faithful, self-contained rendering of foxglove-sdk's schemas/jsonschema/
# SceneUpdate.json (same titles, fields, types and required lists), built from
# its shared parts; the newer optional message_id/lineage fields are left out.


def _num(desc: str) -> dict[str, Any]:
    return {"type": "number", "description": desc}


def _obj(title: str, desc: str, props: dict[str, Any], required: Sequence[str]) -> dict[str, Any]:
    return {
        "title": title, "description": desc, "type": "object",
        "properties": props, "required": list(required),
    }


def _time(desc: str) -> dict[str, Any]:
    return {
        "type": "object", "title": "time", "description": desc,
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
    }


def _duration(desc: str) -> dict[str, Any]:
    return {
        "type": "object", "title": "duration", "description": desc,
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
    }


def _vector3(desc: str) -> dict[str, Any]:
    axes = {a: _num(f"{a} coordinate length") for a in "xyz"}
    return _obj("foxglove.Vector3", desc, axes, "xyz")


def _point3(desc: str) -> dict[str, Any]:
    axes = {a: _num(f"{a} coordinate position") for a in "xyz"}
    return _obj("foxglove.Point3", desc, axes, "xyz")


def _quaternion() -> dict[str, Any]:
    comps = {a: _num(f"{a} value") for a in "xyzw"}
    return _obj("foxglove.Quaternion", "Quaternion denoting orientation in 3D space", comps, "xyzw")


def _pose(desc: str) -> dict[str, Any]:
    return _obj(
        "foxglove.Pose", desc,
        {"position": _vector3("Point denoting position in 3D space"),
         "orientation": _quaternion()},
        ["position", "orientation"],
    )


def _color(desc: str) -> dict[str, Any]:
    names = {"r": "Red", "g": "Green", "b": "Blue", "a": "Alpha"}
    comps = {c: _num(f"{v} value between 0 and 1") for c, v in names.items()}
    return _obj("foxglove.Color", desc, comps, "rgba")


def _array(items: dict[str, Any], desc: str) -> dict[str, Any]:
    return {"type": "array", "items": items, "description": desc}


def _enum(title: str, desc: str, values: Sequence[tuple[str, int, str]]) -> dict[str, Any]:
    return {
        "title": title, "description": desc,
        "oneOf": [{"title": t, "const": c, "description": d} for t, c, d in values],
    }


_INDICES = {
    "type": "array", "items": {"type": "integer", "minimum": 0},
    "description": "Indices into the `points` and `colors` attribute arrays, which can be used "
    "to avoid duplicating attribute data.\n\nIf omitted or empty, indexing will not be used. "
    "This default behavior is equivalent to specifying [0, 1, ..., N-1] for the indices "
    "(where N is the number of `points` provided).",
}


def _primitives() -> dict[str, Any]:
    arrow = _obj(
        "foxglove.ArrowPrimitive", "A primitive representing an arrow",
        {
            "pose": _pose("Position of the arrow's tail and orientation of the arrow. Identity "
                          "orientation means the arrow points in the +x direction."),
            "shaft_length": _num("Length of the arrow shaft"),
            "shaft_diameter": _num("Diameter of the arrow shaft"),
            "head_length": _num("Length of the arrow head"),
            "head_diameter": _num("Diameter of the arrow head"),
            "color": _color("Color of the arrow"),
        },
        ["pose", "shaft_length", "shaft_diameter", "head_length", "head_diameter", "color"],
    )
    cube = _obj(
        "foxglove.CubePrimitive", "A primitive representing a cube or rectangular prism",
        {"pose": _pose("Position of the center of the cube and orientation of the cube"),
         "size": _vector3("Size of the cube along each axis"),
         "color": _color("Color of the cube")},
        ["pose", "size", "color"],
    )
    sphere = _obj(
        "foxglove.SpherePrimitive", "A primitive representing a sphere or ellipsoid",
        {"pose": _pose("Position of the center of the sphere and orientation of the sphere"),
         "size": _vector3("Size (diameter) of the sphere along each axis"),
         "color": _color("Color of the sphere")},
        ["pose", "size", "color"],
    )
    cylinder = _obj(
        "foxglove.CylinderPrimitive",
        "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
        {
            "pose": _pose("Position of the center of the cylinder and orientation of the "
                          "cylinder. The flat face(s) are perpendicular to the z-axis."),
            "size": _vector3("Size of the cylinder's bounding box"),
            "bottom_scale": _num("0-1, ratio of the diameter of the cylinder's bottom face "
                                 "(min z) to the bottom of the bounding box"),
            "top_scale": _num("0-1, ratio of the diameter of the cylinder's top face (max z) "
                              "to the top of the bounding box"),
            "color": _color("Color of the cylinder"),
        },
        ["pose", "size", "bottom_scale", "top_scale", "color"],
    )
    line = _obj(
        "foxglove.LinePrimitive", "A primitive representing a series of points connected by lines",
        {
            "type": _enum("foxglove.LineType", "Drawing primitive to use for lines", [
                ("LINE_STRIP", 0, "Connected line segments: 0-1, 1-2, ..., (n-1)-n"),
                ("LINE_LOOP", 1, "Closed polygon: 0-1, 1-2, ..., (n-1)-n, n-0"),
                ("LINE_LIST", 2, "Individual line segments: 0-1, 2-3, 4-5, ..."),
            ]),
            "pose": _pose("Origin of lines relative to reference frame"),
            "thickness": _num("Line thickness"),
            "scale_invariant": {
                "type": "boolean",
                "description": "Indicates whether `thickness` is a fixed size in screen pixels "
                "(true), or specified in world coordinates and scales with distance from the "
                "camera (false)",
            },
            "points": _array(_point3("A point representing a position in 3D space"),
                             "Points along the line"),
            "color": _color("Solid color to use for the whole line. Ignored if `colors` is "
                            "non-empty."),
            "colors": _array(_color("A color in RGBA format"),
                             "Per-point colors (if non-empty, must have the same length as "
                             "`points`)."),
            "indices": _INDICES,
        },
        ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"],
    )
    triangles = _obj(
        "foxglove.TriangleListPrimitive",
        "A primitive representing a set of triangles or a surface tiled by triangles",
        {
            "pose": _pose("Origin of triangles relative to reference frame"),
            "points": _array(_point3("A point representing a position in 3D space"),
                             "Vertices to use for triangles, interpreted as a list of triples "
                             "(0-1-2, 3-4-5, ...)"),
            "color": _color("Solid color to use for the whole shape. Ignored if `colors` is "
                            "non-empty."),
            "colors": _array(_color("A color in RGBA format"),
                             "Per-vertex colors (if specified, must have the same length as "
                             "`points`)."),
            "indices": _INDICES,
        },
        ["pose", "points", "color", "colors", "indices"],
    )
    text = _obj(
        "foxglove.TextPrimitive", "A primitive representing a text label",
        {
            "pose": _pose("Position of the center of the text box and orientation of the text. "
                          "Identity orientation means the text is oriented in the xy-plane and "
                          "flows from -x to +x."),
            "billboard": {"type": "boolean",
                          "description": "Whether the text should respect `pose.orientation` "
                          "(false) or always face the camera (true)"},
            "font_size": _num("Font size (height of one line of text)"),
            "scale_invariant": {"type": "boolean",
                                "description": "Indicates whether `font_size` is a fixed size "
                                "in screen pixels (true), or specified in world coordinates and "
                                "scales with distance from the camera (false)"},
            "color": _color("Color of the text"),
            "text": {"type": "string", "description": "Text"},
        },
        ["pose", "billboard", "font_size", "scale_invariant", "color", "text"],
    )
    model = _obj(
        "foxglove.ModelPrimitive",
        "A primitive representing a 3D model file loaded from an external URL or embedded data",
        {
            "pose": _pose("Origin of model relative to reference frame"),
            "scale": _vector3("Scale factor to apply to the model along each axis"),
            "color": _color("Solid color to use for the whole model if `override_color` is "
                            "true."),
            "override_color": {"type": "boolean",
                               "description": "Whether to use the color specified in `color` "
                               "instead of any materials embedded in the original model."},
            "url": {"type": "string", "description": "URL pointing to model file. One of `url` "
                    "or `data` should be non-empty."},
            "media_type": {"type": "string", "description": "Media type of embedded model "
                           "(e.g. `model/gltf-binary`). Required if `data` is provided instead "
                           "of `url`. Overrides the inferred media type if `url` is provided."},
            "data": {"type": "string", "contentEncoding": "base64",
                     "description": "Embedded model. One of `url` or `data` should be non-empty. "
                     "If `data` is non-empty, `media_type` must be set to indicate the type of "
                     "the data."},
        },
        ["pose", "scale", "color", "override_color", "url", "media_type", "data"],
    )
    return {
        "arrows": _array(arrow, "Arrow primitives"),
        "cubes": _array(cube, "Cube primitives"),
        "spheres": _array(sphere, "Sphere primitives"),
        "cylinders": _array(cylinder, "Cylinder primitives"),
        "lines": _array(line, "Line primitives"),
        "triangles": _array(triangles, "Triangle list primitives"),
        "texts": _array(text, "Text primitives"),
        "models": _array(model, "Model primitives"),
    }


def scene_update_schema() -> dict[str, Any]:
    """The JSON schema of ``foxglove.SceneUpdate`` (see the comment above)."""
    kv = _obj(
        "foxglove.KeyValuePair", "A key with its associated value",
        {"key": {"type": "string", "description": "Key"},
         "value": {"type": "string", "description": "Value"}},
        ["key", "value"],
    )
    entity_props = {
        "timestamp": _time("Timestamp of the entity"),
        "frame_id": {"type": "string", "description": "Frame of reference"},
        "id": {"type": "string", "description": "Identifier for the entity. A entity will "
               "replace any prior entity on the same topic with the same `id`."},
        "lifetime": _duration("Length of time (relative to `timestamp`) after which the entity "
                              "should be automatically removed. Zero value indicates the entity "
                              "should remain visible until it is replaced or deleted."),
        "frame_locked": {"type": "boolean", "description": "Whether the entity should keep its "
                         "location in the fixed frame (false) or follow the frame specified in "
                         "`frame_id` as it moves relative to the fixed frame (true)"},
        "metadata": _array(kv, "Additional user-provided metadata associated with the entity. "
                           "Keys must be unique."),
        **_primitives(),
    }
    entity = _obj(
        "foxglove.SceneEntity",
        "A visual element in a 3D scene. An entity may be composed of multiple primitives which "
        "all share the same frame of reference.",
        entity_props, list(entity_props),
    )
    deletion = _obj(
        "foxglove.SceneEntityDeletion", "Command to remove previously published entities",
        {
            "timestamp": _time("Timestamp of the deletion. Only matching entities earlier than "
                               "this timestamp will be deleted."),
            "type": _enum(
                "foxglove.SceneEntityDeletionType", "Type of deletion action to perform", [
                ("MATCHING_ID", 0,
                 "Delete the existing entity on the same topic that has the provided `id`"),
                ("ALL", 1, "Delete all existing entities on the same topic"),
                ]),
            "id": {"type": "string",
                   "description": "Identifier which must match if `type` is `MATCHING_ID`."},
        },
        ["timestamp", "type", "id"],
    )
    schema = {
        "title": "foxglove.SceneUpdate",
        "description": "An update to the entities displayed in a 3D scene",
        "$comment": "Subset-compatible rendering of foxglove-sdk "
        "schemas/jsonschema/SceneUpdate.json",
        "type": "object",
        "properties": {
            "deletions": _array(deletion, "Scene entities to delete"),
            "entities": _array(entity, "Scene entities to add or replace"),
        },
        "required": ["deletions", "entities"],
    }
    return schema


AGENT_STATE_SCHEMA: dict[str, Any] = {
    "title": "swarmscale.AgentState",
    "description": "Agent positions of one evaluation episode at one step (metres, 1e-6 m).",
    "type": "object",
    "properties": {
        "episode": {"type": "integer", "minimum": 0, "description": "Episode index in the job"},
        "step": {"type": "integer", "minimum": 0, "description": "Step t (0 = start state)"},
        "t": {"type": "number", "description": "Simulation time within the episode, s"},
        "x": {"type": "array", "items": {"type": "number"}, "description": "x of agent i, m"},
        "y": {"type": "array", "items": {"type": "number"}, "description": "y of agent i, m"},
    },
    "required": ["episode", "step", "t", "x", "y"],
    "additionalProperties": False,
}
"""JSON schema of the ``/state`` channel."""

# --- message builders -------------------------------------------------------

_IDENTITY_Q = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _pose_at(x: float, y: float, z: float = 0.0) -> dict[str, Any]:
    return {"position": {"x": x, "y": y, "z": z}, "orientation": dict(_IDENTITY_Q)}


def _rgba(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


def _agent_color(i: int, n: int, alpha: float = 1.0) -> dict[str, float]:
    """A distinct colour per agent (evenly spaced hues)."""
    import colorsys

    r, g, b = colorsys.hsv_to_rgb(i / max(n, 1), 0.75, 0.9)
    return _rgba(round(r, 3), round(g, 3), round(b, 3), alpha)


def _entity(ns: int, entity_id: str, **prims: list) -> dict[str, Any]:
    ent: dict[str, Any] = {
        "timestamp": _stamp(ns), "frame_id": FRAME, "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False, "metadata": [],
    }
    for key in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"):
        ent[key] = prims.get(key, [])
    return ent


def _cylinder(x: float, y: float, radius: float, height: float, color: dict) -> dict[str, Any]:
    return {
        "pose": _pose_at(x, y, height / 2),
        "size": {"x": 2 * radius, "y": 2 * radius, "z": height},
        "bottom_scale": 1.0, "top_scale": 1.0, "color": color,
    }


_JSON = {"separators": (",", ":")}


def _sphere_parts(n: int, diameter: float) -> list[tuple[str, str]]:
    """Per-agent JSON text around the x and y of its sphere (the per-step hot path)."""
    size = json.dumps({"x": diameter, "y": diameter, "z": diameter}, **_JSON)
    orient = json.dumps(_IDENTITY_Q, **_JSON)
    parts = []
    for i in range(n):
        color = json.dumps(_agent_color(i, n), **_JSON)
        parts.append(('{"pose":{"position":{"x":',
                      f',"z":0.0}},"orientation":{orient}}},"size":{size},"color":{color}}}'))
    return parts


def _agents_json(ns: int, xs: list[float], ys: list[float], parts: list[tuple[str, str]]) -> str:
    """The ``agents`` entity of one step as JSON text (same as ``json.dumps`` of the dict)."""
    spheres = ",".join(
        f"{a}{x!r},\"y\":{y!r}{b}" for x, y, (a, b) in zip(xs, ys, parts, strict=True)
    )
    head = json.dumps(_entity(ns, "agents"), **_JSON)
    return head.replace('"spheres":[]', f'"spheres":[{spheres}]', 1)


def _static_entities(
    ns: int, xs: list[list[float]], ys: list[list[float]], trail_colors: list[dict],
    goal: Sequence[float], goal_radius: float, obstacle_center: Sequence[float] | None,
    obstacle_radius: float, height: float,
) -> str:
    """Goal, obstacle and trail entities of one episode as JSON text (comma-separated)."""
    n, steps = len(xs[0]), len(xs)
    entities = [_entity(ns, "goal", cylinders=[
        _cylinder(goal[0], goal[1], goal_radius, 0.005, _rgba(0, 0, 0, 0.8))])]
    if obstacle_center is not None:
        entities.append(_entity(ns, "obstacle", cylinders=[_cylinder(
            obstacle_center[0], obstacle_center[1], obstacle_radius, height,
            _rgba(0.85, 0.1, 0.1, 0.9))]))
    lines = [
        {"type": 0, "pose": _pose_at(0.0, 0.0), "thickness": 0.01, "scale_invariant": False,
         "points": [{"x": xs[s][i], "y": ys[s][i], "z": 0.0} for s in range(steps)],
         "color": trail_colors[i], "colors": [], "indices": []}
        for i in range(n)
    ]
    entities.append(_entity(ns, "trails", lines=lines))
    return ",".join(json.dumps(ent, **_JSON) for ent in entities)


def episode_time_ns(episode: int, step: int, steps: int, dt: float) -> int:
    """Position of (episode, step) on the file's timeline, in nanoseconds."""
    slot = episode * (steps + 1 + EPISODE_GAP_STEPS) + step
    return int(round(slot * dt * 1e9))


def write_trajectories(
    path: str | Path,
    positions: np.ndarray,
    *,
    dt: float,
    agent_radius: float,
    goal: Sequence[float],
    goal_radius: float,
    obstacle_center: Sequence[float] | None,
    obstacle_radius: float,
    metadata: Mapping[str, Any],
) -> Path:
    """Write all episodes of one evaluation job to an MCAP file, atomically.

    Args:
        path: Destination ``.mcap`` file.
        positions: Agent centres of every episode, start state included.
        dt: Simulation step in seconds.
        agent_radius: Agent disc radius (metres); spheres have diameter 2 * radius.
        goal: Goal position (metres).
        goal_radius: Radius of the drawn goal disc (metres).
        obstacle_center: Obstacle centre, or None for a task without obstacle.
        obstacle_radius: Obstacle radius R (metres).
        metadata: JSON-serialisable values for the ``swarmscale`` metadata record
            (package versions are added).

    Shapes:
        positions: (T + 1, B, N, 2)

    Returns:
        The destination path.

    Raises:
        ValueError: On a bad shape or non-finite positions (nothing written).
    """
    path = Path(path)
    pos = np.round(np.asarray(positions, dtype=np.float64), 6)
    if pos.ndim != 4 or pos.shape[-1] != 2:
        raise ValueError(f"positions: expected (T + 1, B, N, 2), got {pos.shape}")
    if not np.isfinite(pos).all():
        raise ValueError("positions: non-finite values cannot be written as JSON")
    steps, episodes, n = pos.shape[0] - 1, pos.shape[1], pos.shape[2]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    meta = {k: v if isinstance(v, str) else json.dumps(v, sort_keys=True) for k, v in
            metadata.items()}
    meta["versions"] = json.dumps(package_versions(), sort_keys=True)
    meta["time_layout"] = json.dumps({
        "log_time_ns": "(episode * (T + 1 + gap) + step) * dt * 1e9",
        "T": steps, "gap": EPISODE_GAP_STEPS, "dt": dt, "episodes": episodes, "n_agents": n,
    })
    diameter = 2 * agent_radius
    sphere_parts = _sphere_parts(n, diameter)
    trail_colors = [_agent_color(i, n, 0.5) for i in range(n)]
    try:
        with tmp.open("wb") as fh:
            writer = Writer(fh)
            writer.start(profile="", library="swarmscale")
            scene_schema = writer.register_schema(
                name="foxglove.SceneUpdate", encoding="jsonschema",
                data=json.dumps(scene_update_schema()).encode(),
            )
            state_schema = writer.register_schema(
                name="swarmscale.AgentState", encoding="jsonschema",
                data=json.dumps(AGENT_STATE_SCHEMA).encode(),
            )
            scene = writer.register_channel(SCENE_TOPIC, "json", scene_schema)
            state = writer.register_channel(STATE_TOPIC, "json", state_schema)
            writer.add_metadata(METADATA_NAME, meta)
            seq = 0
            for e in range(episodes):
                xs, ys = pos[:, e, :, 0].tolist(), pos[:, e, :, 1].tolist()
                for t in range(steps + 1):
                    ns = episode_time_ns(e, t, steps, dt)
                    agents = _agents_json(ns, xs[t], ys[t], sphere_parts)
                    if t == 0:
                        static = _static_entities(
                            ns, xs, ys, trail_colors, goal, goal_radius, obstacle_center,
                            obstacle_radius, diameter,
                        )
                        deletion = json.dumps([{"timestamp": _stamp(ns), "type": 1, "id": ""}])
                        body = f'{{"deletions":{deletion},"entities":[{agents},{static}]}}'
                    else:
                        body = f'{{"deletions":[],"entities":[{agents}]}}'
                    writer.add_message(scene, log_time=ns, publish_time=ns, sequence=seq,
                                       data=body.encode())
                    x_txt, y_txt = ",".join(map(repr, xs[t])), ",".join(map(repr, ys[t]))
                    st = (f'{{"episode":{e},"step":{t},"t":{round(t * dt, 9)!r},'
                          f'"x":[{x_txt}],"y":[{y_txt}]}}')
                    writer.add_message(state, log_time=ns, publish_time=ns, sequence=seq,
                                       data=st.encode())
                    seq += 1
            writer.finish()
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The ``swarmscale`` metadata record of an MCAP file, JSON values decoded."""
    with Path(path).open("rb") as fh:
        reader = make_reader(fh)
        for record in reader.iter_metadata():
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
    """Positions of one episode from the ``/state`` channel.

    Returns:
        One row per (step, agent): columns ``step`` (int), ``t`` (s), ``agent``
        (int), ``x``, ``y`` (m, rounded to 1e-6), sorted by step then agent.

    Raises:
        ValueError: If the file holds no such episode.
    """
    rows: list[tuple[int, float, int, float, float]] = []
    with Path(path).open("rb") as fh:
        reader = make_reader(fh)
        for _, _, message in reader.iter_messages(topics=[STATE_TOPIC]):
            msg = json.loads(message.data)
            if msg["episode"] != episode:
                continue
            for i, (x, y) in enumerate(zip(msg["x"], msg["y"], strict=True)):
                rows.append((msg["step"], msg["t"], i, x, y))
    if not rows:
        raise ValueError(f"{path}: no episode {episode} on {STATE_TOPIC}")
    df = pd.DataFrame(rows, columns=["step", "t", "agent", "x", "y"])
    return df.sort_values(["step", "agent"], kind="stable").reset_index(drop=True)
