"""MCAP trajectories: counts, JSON-schema validity of every message, read-back values."""

import json

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader

from swarmscale.trajectories import (
    EPISODE_GAP_STEPS,
    SCENE_TOPIC,
    STATE_TOPIC,
    episode_time_ns,
    read_episode,
    read_metadata,
    scene_update_schema,
    write_trajectories,
)

T, B, N = 3, 2, 4


def positions() -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.uniform(-1, 1, size=(T + 1, B, N, 2)).astype(np.float32)


def write(path, obstacle=True):
    return write_trajectories(
        path, positions(), dt=0.1, agent_radius=0.05, goal=(-0.8, 0.8), goal_radius=0.1,
        obstacle_center=(-0.1, 0.1) if obstacle else None, obstacle_radius=0.2,
        metadata={"task": "obstacle_avoidance", "config": {"k": 5}, "episode_seeds": [1, 2]},
    )


@pytest.fixture(scope="module")
def mcap_file(tmp_path_factory):
    return write(tmp_path_factory.mktemp("mcap") / "trajectories.mcap")


def test_schema_is_foxglove_scene_update():
    schema = scene_update_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["title"] == "foxglove.SceneUpdate"
    entity = schema["properties"]["entities"]["items"]
    assert entity["title"] == "foxglove.SceneEntity"
    for key in ("id", "frame_id", "timestamp", "lifetime", "frame_locked", "metadata", "arrows",
                "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"):
        assert key in entity["properties"] and key in entity["required"]
    sphere = entity["properties"]["spheres"]["items"]
    assert sphere["title"] == "foxglove.SpherePrimitive"
    assert sphere["required"] == ["pose", "size", "color"]
    assert "deletions" in schema["required"]


def test_counts_channels_and_every_message_validates(mcap_file):
    counts: dict[str, int] = {}
    validators = {}
    times: dict[str, list[int]] = {}
    with open(mcap_file, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        names = {s.name: s for s in summary.schemas.values()}
        assert set(names) == {"foxglove.SceneUpdate", "swarmscale.AgentState"}
        assert all(s.encoding == "jsonschema" for s in names.values())
        assert all(c.message_encoding == "json" for c in summary.channels.values())
        for schema, channel, message in reader.iter_messages():
            if schema.id not in validators:
                stored = json.loads(schema.data)
                assert stored["title"] == schema.name
                validators[schema.id] = jsonschema.Draft202012Validator(stored)
            validators[schema.id].validate(json.loads(message.data))
            assert message.log_time == message.publish_time
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            times.setdefault(channel.topic, []).append(message.log_time)
    assert counts == {SCENE_TOPIC: B * (T + 1), STATE_TOPIC: B * (T + 1)}
    expected = [episode_time_ns(e, t, T, 0.1) for e in range(B) for t in range(T + 1)]
    assert times[STATE_TOPIC] == expected
    assert expected[T + 1] == round((T + 1 + EPISODE_GAP_STEPS) * 0.1 * 1e9)


def test_scene_content(mcap_file):
    with open(mcap_file, "rb") as fh:
        msgs = [json.loads(m.data) for _, _, m in make_reader(fh).iter_messages([SCENE_TOPIC])]
    first = msgs[0]
    ids = [e["id"] for e in first["entities"]]
    assert ids == ["agents", "goal", "obstacle", "trails"]
    assert first["deletions"][0]["type"] == 1  # clear the previous episode
    agents = first["entities"][0]
    assert len(agents["spheres"]) == N
    p = positions()
    assert agents["spheres"][2]["pose"]["position"]["x"] == pytest.approx(p[0, 0, 2, 0], abs=1e-6)
    trails = first["entities"][3]["lines"]
    assert len(trails) == N and len(trails[0]["points"]) == T + 1
    assert [e["id"] for e in msgs[1]["entities"]] == ["agents"]
    assert msgs[1]["deletions"] == []


def test_read_episode_and_metadata(mcap_file):
    df = read_episode(mcap_file, 1)
    assert list(df.columns) == ["step", "t", "agent", "x", "y"]
    assert len(df) == (T + 1) * N
    p = positions()
    row = df[(df.step == 2) & (df.agent == 3)].iloc[0]
    assert row.x == pytest.approx(p[2, 1, 3, 0], abs=1e-6)
    assert row.y == pytest.approx(p[2, 1, 3, 1], abs=1e-6)
    assert row.t == pytest.approx(0.2)
    meta = read_metadata(mcap_file)
    assert meta["config"] == {"k": 5} and meta["episode_seeds"] == [1, 2]
    assert "torch" in meta["versions"]
    assert meta["time_layout"]["gap"] == EPISODE_GAP_STEPS
    with pytest.raises(ValueError, match="no episode 7"):
        read_episode(mcap_file, 7)


def test_no_obstacle_and_atomic(tmp_path):
    path = write(tmp_path / "a.mcap", obstacle=False)
    with open(path, "rb") as fh:
        first = json.loads(next(iter(make_reader(fh).iter_messages([SCENE_TOPIC])))[2].data)
    assert [e["id"] for e in first["entities"]] == ["agents", "goal", "trails"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap"]
