"""``LiveReplay`` without a network: what it logs on each channel for frames of a fixed
camera (on ``/tf_static``, once, as replay.mcap) and of a moving one (on ``/tf``, per
frame, never on ``/tf_static``), decoded by mcap_ros2."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
from fox_client import decode

from hri_tools.logs import schemas as sch
from hri_tools.replay.run import FrameEvent
from hri_tools.robot import load_robot
from hri_tools.view.live import LiveReplay


class _Channel:
    def __init__(self, log: list, topic: str, schema_name: str) -> None:
        self._log, self.topic, self.schema_name = log, topic, schema_name

    def log(self, data: bytes, *, log_time: int) -> None:
        self._log.append((self.topic, log_time, decode(self.schema_name, sch.SCHEMAS[
            self.schema_name], data)))


class _Server:
    """What LiveReplay uses of a ViewServer, recording every message."""

    def __init__(self) -> None:
        self.sent: list[tuple[str, int, object]] = []
        self.subscribed: set[str] = set()

    def channel(self, topic: str, *, schema_name: str, **_: object) -> _Channel:
        return _Channel(self.sent, topic, schema_name)

    def new_subscriptions(self) -> set[str]:
        out, self.subscribed = self.subscribed, set()
        return out

    def wait_for_subscriber(self) -> bool:
        return True

    def broadcast_time(self, t_ns: int) -> None:
        return None

    def by_topic(self) -> dict[str, list[tuple[int, object]]]:
        out: dict[str, list] = defaultdict(list)
        for topic, t, msg in self.sent:
            out[topic].append((t, msg))
        return out


def _event(t: float, T_bd: np.ndarray, fixed: bool, q: np.ndarray) -> FrameEvent:
    return FrameEvent(t, q, np.zeros((2, 3)), None, T_bd, None, np.nan, "arm_left", (),
                      np.zeros(0), 0.3, 0.1, camera_fixed=fixed)


def _pose(x: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, 0.5, 1.5)
    return T


def _camera_edges(msgs, root: str) -> list[tuple[int, float]]:
    return [(t, tf.transform.translation.x) for t, m in msgs for tf in m.transforms
            if (tf.header.frame_id, tf.child_frame_id) == (root, sch.DEPTH_FRAME)]


@pytest.mark.parametrize("fixed", [True, False])
def test_the_camera_is_static_when_fixed_and_on_tf_when_it_moves(fixed):
    model = load_robot()
    server = _Server()
    live = LiveReplay(server, model, wait=False)  # type: ignore[arg-type]
    q = np.zeros(model.n)
    poses = [_pose(1.0), _pose(1.0) if fixed else _pose(1.2), _pose(1.0) if fixed else
             _pose(1.4)]
    for k, T in enumerate(poses):
        if k == 2:  # a late subscriber gets the latched topics, at the current frame
            server.subscribed = {sch.TF_STATIC_TOPIC}
        live(_event(0.1 * (k + 1), T, fixed, q))
    got = server.by_topic()
    static, tf = got[sch.TF_STATIC_TOPIC], got[sch.TF_TOPIC]
    assert [t for t, _ in static] == [100_000_000, 300_000_000]  # first frame, subscriber
    assert [t for t, _ in got[sch.ROBOT_DESCRIPTION_TOPIC]] == [100_000_000, 300_000_000]
    if fixed:
        assert [x for _, x in _camera_edges(static, model.root)] == [1.0, 1.0]
        assert _camera_edges(tf, model.root) == []
    else:
        assert _camera_edges(static, model.root) == []
        assert _camera_edges(tf, model.root) == [(100_000_000, 1.0), (200_000_000, 1.2),
                                                  (300_000_000, 1.4)]
    # every frame still has one parent, on one of the two topics
    pairs = [(tf_.header.frame_id, tf_.child_frame_id) for _, m in static[:1] + tf[:1]
             for tf_ in m.transforms]
    children = [c for _, c in pairs]
    assert len(children) == len(set(children)) and sch.DEPTH_FRAME in children
