"""Stream a rollout live to the Foxglove app through the Foxglove SDK's WebSocket server.

``swarmscale view --task obstacle_avoidance --variant dgql --policy
results/train/.../policy.pt --n 20`` plays a few greedy episodes of a policy
(or a baseline) and streams them at simulation speed; open the printed
``app.foxglove.dev`` link (or the desktop app, "Open connection",
``ws://127.0.0.1:8765``). The messages are exactly those of the MCAP files
(:func:`swarmscale.evaluation.trajectories.scene_messages`): ``/scene`` and ``/state``.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import numpy as np

from swarmscale.evaluation.trajectories import (
    SCENE_TOPIC,
    STATE_TOPIC,
    Scene,
    checked_positions,
    episode_time_ns,
    scene_messages,
)

log = logging.getLogger(__name__)

__all__ = ["stream"]


def stream(
    positions: np.ndarray,
    scene: Scene,
    *,
    port: int = 8765,
    host: str = "127.0.0.1",
    speed: float = 1.0,
    loops: int = 1,
    context=None,
    on_start: Callable[[str], None] | None = None,
    sleep: Callable[[float], None] = time.sleep,
) -> int:
    """Serve ``positions`` on a Foxglove WebSocket server, paced at ``speed`` x real time.

    Args:
        positions: Agent centres of every episode, start state included.
        scene: The clock and the static geometry the agents are drawn in.
        port: WebSocket port (0: any free port).
        host: Interface to bind.
        speed: Playback speed; ``inf`` streams without pausing.
        loops: Times to play all episodes (0: until interrupted).
        context: A ``foxglove.Context`` to log to (default: a new one); an MCAP
            writer opened on the same context records the stream.
        on_start: Called with the app URL once the server listens.
        sleep: The pause function (tests pass a no-op).

    Shapes:
        positions: (T + 1, B, N, 2)

    Returns:
        The number of scene messages sent.

    Raises:
        ValueError: On bad positions or a non-positive speed.
    """
    import foxglove
    from foxglove.channels import PosesInFrameChannel, SceneUpdateChannel

    if not speed > 0:
        raise ValueError(f"speed: must be > 0, got {speed}")
    pos = checked_positions(positions)
    ctx = context if context is not None else foxglove.Context()
    server = foxglove.start_server(name="swarmscale", host=host, port=port, context=ctx)
    sent = 0
    try:
        url = server.app_url()
        if on_start is not None:
            on_start(url)
        log.info("streaming %d episodes on ws://%s:%d (%s)", pos.shape[1], host, server.port, url)
        scene_ch = SceneUpdateChannel(SCENE_TOPIC, context=ctx)
        state_ch = PosesInFrameChannel(STATE_TOPIC, context=ctx)
        # each loop continues the timeline, so the app never sees time run backwards
        span = episode_time_ns(pos.shape[1], 0, pos.shape[0] - 1, scene.dt)
        loop = 0
        while loops == 0 or loop < loops:
            for ns, update, poses in scene_messages(pos, scene):
                scene_ch.log(update, log_time=ns + loop * span)
                state_ch.log(poses, log_time=ns + loop * span)
                sent += 1
                if np.isfinite(speed):
                    sleep(scene.dt / speed)
            loop += 1
    finally:
        server.stop()
    return sent
