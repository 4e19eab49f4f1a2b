"""Live streaming through the Foxglove SDK's WebSocket server (recorded by an MCAP sink)."""

import foxglove
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from swarmscale.cli import main
from swarmscale.evaluation.trajectories import SCENE_TOPIC, STATE_TOPIC, Scene
from swarmscale.evaluation.viewer import stream

SCENE = Scene(dt=0.1, agent_radius=0.05, goal=(-0.8, 0.8), goal_radius=0.1,
              obstacle_center=None, obstacle_radius=0.2)


def test_stream_sends_every_step_of_every_loop(tmp_path):
    pos = np.random.default_rng(0).uniform(-1, 1, size=(4, 2, 3, 2))  # T = 3, 2 episodes
    ctx = foxglove.Context()
    writer = foxglove.open_mcap(tmp_path / "live.mcap", context=ctx)  # records the stream
    urls, pauses = [], []
    sent = stream(pos, SCENE, port=0, loops=2, speed=2.0, context=ctx,
                  on_start=urls.append, sleep=pauses.append)
    writer.close()
    assert sent == 2 * 2 * 4
    assert pauses == [pytest.approx(0.05)] * sent  # dt / speed per step
    assert "ds=foxglove-websocket" in urls[0]
    with open(tmp_path / "live.mcap", "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        msgs = list(reader.iter_decoded_messages())
    times = [m.log_time for _, c, m, _ in msgs if c.topic == STATE_TOPIC]
    assert len(times) == sent and times == sorted(times)  # the second loop continues time
    first = next(d for _, c, _, d in msgs if c.topic == SCENE_TOPIC)
    assert [e.id for e in first.entities] == ["agents", "goal", "trails"]


def test_bad_speed_is_named():
    with pytest.raises(ValueError, match="speed"):
        stream(np.zeros((2, 1, 2, 2)), SCENE, port=0, speed=0)


def test_cli_view_streams_a_baseline(capsys):
    code = main(["view", "--task", "go_to_position", "--variant", "greedy", "--n", "3",
                 "--episodes", "1", "--port", "0", "--speed", "inf", "--loops", "1"])
    out = capsys.readouterr().out
    assert code == 0 and "open https://app.foxglove.dev" in out and "streamed 101 steps" in out


def test_cli_view_without_checkpoint_is_an_input_error(capsys):
    assert main(["view", "--task", "go_to_position", "--variant", "dgql", "--port", "0"]) == 2
    assert "needs a checkpoint" in capsys.readouterr().err
