"""MCAP trajectories through the Foxglove SDK: official schemas, decoded content, same bytes."""

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from swarmscale.evaluation.trajectories import (
    EPISODE_GAP_STEPS,
    SCENE_TOPIC,
    STATE_TOPIC,
    Recording,
    Scene,
    episode_step,
    episode_time_ns,
    read_episode,
    read_metadata,
    write_recording,
    write_trajectories,
)

T, B, N = 3, 2, 4


def positions() -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.uniform(-1, 1, size=(T + 1, B, N, 2)).astype(np.float32)


def write(path, obstacle=True, pos=None):
    return write_trajectories(
        path, positions() if pos is None else pos,
        Scene(dt=0.1, agent_radius=0.05, goal=(-0.8, 0.8), goal_radius=0.1,
              obstacle_center=(-0.1, 0.1) if obstacle else None, obstacle_radius=0.2),
        metadata={"task": "obstacle_avoidance", "config": {"k": 5}, "episode_seeds": [1, 2]},
    )


@pytest.fixture(scope="module")
def mcap_file(tmp_path_factory):
    return write(tmp_path_factory.mktemp("mcap") / "trajectories.mcap")


def decoded(path, topic):
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        return [(m, d) for _, _, m, d in reader.iter_decoded_messages(topics=[topic])]


def test_channels_use_the_sdk_official_protobuf_schemas(mcap_file):
    from foxglove.messages import PosesInFrame, SceneUpdate

    with open(mcap_file, "rb") as fh:
        summary = make_reader(fh).get_summary()
    by_topic = {c.topic: (c, summary.schemas[c.schema_id]) for c in summary.channels.values()}
    assert set(by_topic) == {SCENE_TOPIC, STATE_TOPIC}
    for topic, name in ((SCENE_TOPIC, "foxglove.SceneUpdate"), (STATE_TOPIC,
                                                                 "foxglove.PosesInFrame")):
        channel, schema = by_topic[topic]
        assert (channel.message_encoding, schema.encoding, schema.name) == ("protobuf",
                                                                            "protobuf", name)
    # the embedded schema is the SDK's own descriptor (no hand-written schema anywhere)
    assert by_topic[SCENE_TOPIC][1].data == SceneUpdate.get_schema().data
    assert by_topic[STATE_TOPIC][1].data == PosesInFrame.get_schema().data


def test_counts_and_timeline(mcap_file):
    scene, state = decoded(mcap_file, SCENE_TOPIC), decoded(mcap_file, STATE_TOPIC)
    assert len(scene) == len(state) == B * (T + 1)
    expected = [episode_time_ns(e, t, T, 0.1) for e in range(B) for t in range(T + 1)]
    assert [m.log_time for m, _ in state] == expected
    assert expected[T + 1] == round((T + 1 + EPISODE_GAP_STEPS) * 0.1 * 1e9)
    assert [episode_step(ns, T, 0.1) for ns in expected] == [(e, t) for e in range(B)
                                                             for t in range(T + 1)]
    m, d = state[5]
    assert d.timestamp.seconds * 10**9 + d.timestamp.nanos == m.log_time


def test_scene_content(mcap_file):
    msgs = [d for _, d in decoded(mcap_file, SCENE_TOPIC)]
    first = msgs[0]
    assert [e.id for e in first.entities] == ["agents", "goal", "obstacle", "trails"]
    assert len(first.deletions) == 1 and first.deletions[0].type == 1  # clear the last episode
    agents = first.entities[0]
    assert len(agents.spheres) == N and agents.frame_id == "world"
    p = positions()
    assert agents.spheres[2].pose.position.x == pytest.approx(p[0, 0, 2, 0], abs=1e-6)
    assert agents.spheres[0].size.x == pytest.approx(0.1)
    obstacle = first.entities[2].cylinders[0]
    assert (obstacle.pose.position.x, obstacle.size.x) == pytest.approx((-0.1, 0.4))
    trails = first.entities[3].lines
    assert len(trails) == N and len(trails[0].points) == T + 1
    assert trails[1].points[T].y == pytest.approx(p[T, 0, 1, 1], abs=1e-6)
    assert [e.id for e in msgs[1].entities] == ["agents"] and len(msgs[1].deletions) == 0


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


def test_rerun_writes_identical_bytes(tmp_path, mcap_file):
    again = write(tmp_path / "again.mcap")
    assert again.read_bytes() == mcap_file.read_bytes()
    other = positions()
    other[1, 0, 0, 0] += 0.5
    assert write(tmp_path / "other.mcap", pos=other).read_bytes() != mcap_file.read_bytes()


def test_recorded_bytes_equal_the_sdk_typed_channels(tmp_path, mcap_file):
    """Encoded messages on raw channels give the file the SDK's typed channels write."""
    from swarmscale.bench.eval_reference import reference_write_trajectories

    scene = Scene(dt=0.1, agent_radius=0.05, goal=(-0.8, 0.8), goal_radius=0.1,
                  obstacle_center=(-0.1, 0.1), obstacle_radius=0.2)
    meta = {"task": "obstacle_avoidance", "config": {"k": 5}, "episode_seeds": [1, 2]}
    typed = reference_write_trajectories(tmp_path / "typed.mcap", positions(), scene,
                                         metadata=meta)
    assert typed.read_bytes() == mcap_file.read_bytes()
    # one recording, several files: the same bytes as writing each from the positions
    recording = Recording.of(positions(), scene)
    assert (recording.steps, recording.episodes, recording.n_agents) == (T, B, N)
    assert len(recording.messages) == B * (T + 1)
    for name in ("a.mcap", "b.mcap"):
        path = write_recording(tmp_path / name, recording, metadata=meta)
        assert path.read_bytes() == mcap_file.read_bytes()
    other = write_recording(tmp_path / "c.mcap", recording, metadata={**meta, "seed": 3})
    assert other.read_bytes() != mcap_file.read_bytes() and read_metadata(other)["seed"] == 3


def test_no_obstacle_atomic_and_bad_input(tmp_path):
    path = write(tmp_path / "a.mcap", obstacle=False)
    first = decoded(path, SCENE_TOPIC)[0][1]
    assert [e.id for e in first.entities] == ["agents", "goal", "trails"]
    bad = positions()
    bad[0, 0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        write(tmp_path / "b.mcap", pos=bad)
    with pytest.raises(ValueError, match=r"\(T \+ 1, B, N, 2\)"):
        write(tmp_path / "c.mcap", pos=positions()[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap"]


def test_scene_of_a_task_takes_its_geometry():
    from swarmscale.config import TaskConfig

    task = TaskConfig(name="obstacle_avoidance", goal=(0.5, -0.25), obstacle_center=(0.1, 0.2),
                      obstacle_radius=0.3, agent_radius=0.07, dt=0.05)
    assert Scene.of(task, goal_radius=0.12) == Scene(
        dt=0.05, agent_radius=0.07, goal=(0.5, -0.25), goal_radius=0.12,
        obstacle_center=(0.1, 0.2), obstacle_radius=0.3)
    assert Scene.of(TaskConfig(name="go_to_position"), 0.1).obstacle_center is None
