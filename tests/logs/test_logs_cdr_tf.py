"""TFMessages one by one and in bulk: the same bytes, and rosbags' serialiser's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from hri_tools.geometry import quaternion
from hri_tools.logs import LogWriteError, LogWriter
from hri_tools.logs import cdr_encode as enc
from hri_tools.logs import schemas as sch
from hri_tools.logs.cdr_encode import pose_rows
from hri_tools.logs.cdr_tf import TfLayout, tf_message

TS = get_typestore(Stores.ROS2_HUMBLE)


def _transforms(n: int, seed: int) -> np.ndarray:
    """(n, 4, 4): random rotations plus the cases that pick each branch of Shepperd's method
    (identity, half turns about x, y, z, ties between diagonal combinations)."""
    rng = np.random.default_rng(seed)
    T = np.tile(np.eye(4), (n, 1, 1))
    for k in range(n):
        q = quaternion.normalize(rng.normal(size=4))
        T[k, :3, :3] = quaternion.to_matrix(q)
        T[k, :3, 3] = rng.uniform(-2, 2, 3)
    special = [np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]),
               np.diag([-1.0, -1, 1]), quaternion.to_matrix(quaternion.normalize([1, 1, 0, 0])),
               quaternion.to_matrix(quaternion.normalize([0, 1, 1, 0])),
               quaternion.to_matrix(quaternion.normalize([1, 1, 1, 1]))]
    for k, R in enumerate(special[:n]):
        T[k, :3, :3] = R
    return T


def test_pose_rows_are_bit_identical_to_from_matrix() -> None:
    T = _transforms(400, seed=1)
    rows = pose_rows(T.reshape(20, 20, 4, 4)).reshape(400, 7)
    for k in range(400):
        assert rows[k].tobytes() == np.array(enc.pose_values(T[k])).tobytes(), k
    poses = rows.reshape(20, 20, 7)
    assert pose_rows(poses) is poses  # ROS poses pass through


@pytest.mark.parametrize("frames", [[("base_link", "a")],
                                    [("base_link", f"link_{i}" + "x" * i) for i in range(9)],
                                    [("", ""), ("ab", "abc"), ("world", "camera_depth_optical")]])
def test_layout_equals_per_message_encoder_and_rosbags(frames: list[tuple[str, str]]) -> None:
    m, n = 5, len(frames)
    T = _transforms(m * n, seed=n).reshape(m, n, 4, 4)
    stamps = np.array([[10**9 * (k + 1) + 7 * i + k for i in range(n)] for k in range(m)])
    stamps[0, 0] = 0
    stamps[-1, -1] = (2**31 - 1) * 10**9 + 999_999_999
    layout = TfLayout(frames)
    rows = layout.encode(stamps, pose_rows(T))
    assert rows.shape == (m, layout.size) and rows.dtype == np.uint8
    Ty = TS.types
    for k in range(m):
        trs = [(p, c, T[k, i]) for i, (p, c) in enumerate(frames)]
        ours = bytes(tf_message(stamps[k].tolist(), trs))
        assert rows[k].tobytes() == ours
        ref = Ty[sch.TF_MESSAGE](transforms=[
            Ty["geometry_msgs/msg/TransformStamped"](
                header=Ty["std_msgs/msg/Header"](
                    stamp=Ty["builtin_interfaces/msg/Time"](sec=int(s) // 10**9,
                                                            nanosec=int(s) % 10**9),
                    frame_id=p),
                child_frame_id=c,
                transform=Ty["geometry_msgs/msg/Transform"](
                    translation=Ty["geometry_msgs/msg/Vector3"](x=v[0], y=v[1], z=v[2]),
                    rotation=Ty["geometry_msgs/msg/Quaternion"](x=v[3], y=v[4], z=v[5],
                                                                w=v[6])))
            for (p, c), s, v in zip(frames, stamps[k], pose_rows(T[k]), strict=True)])
        assert rows[k].tobytes() == bytes(TS.serialize_cdr(ref, sch.TF_MESSAGE))


def test_layout_rejects_bad_input() -> None:
    layout = TfLayout([("a", "b"), ("a", "c")])
    with pytest.raises(LogWriteError, match="2 transforms: got stamps"):
        layout.encode(np.zeros((3, 1), int), np.zeros((3, 2, 7)))
    for bad in (-1, 2**31 * 10**9):
        with pytest.raises(LogWriteError, match="builtin_interfaces/Time"):
            layout.encode(np.full((1, 2), bad), np.zeros((1, 2, 7)))


def _messages(path: Path) -> list[tuple[str, int, int, bytes]]:
    with path.open("rb") as f:
        return [(c.topic, m.log_time, m.sequence, m.data)
                for _, c, m in make_reader(f).iter_messages()]


def test_series_writes_what_write_tf_writes(tmp_path: Path) -> None:
    frames = [("base_link", f"link_{i}") for i in range(6)]
    T = _transforms(4 * 6, seed=3).reshape(4, 6, 4, 4)
    stamps = [10**9 + 10**7 * k for k in range(4)]
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    with LogWriter(a) as w:
        for k, t in enumerate(stamps):
            w.write_joint_state(t, ["j"], [0.1 * k])
            w.write_tf(t, [(p, c, T[k, i]) for i, (p, c) in enumerate(frames)])
    with LogWriter(b) as w:
        series = w.encode_tf_series(stamps, frames, T)
        for k, t in enumerate(stamps):  # interleaved with another topic, one at a time
            w.write_joint_state(t, ["j"], [0.1 * k])
            w.write_encoded(series, k)
    assert _messages(a) == _messages(b)
    c = tmp_path / "c.mcap"
    with LogWriter(c) as w:  # ROS poses (7,) are written as given
        w.write_encoded(w.encode_tf_series(stamps, frames, pose_rows(T), static=True))
    assert [m[3] for m in _messages(c)] == [m[3] for m in _messages(a) if m[0] == "/tf"]
    assert {m[0] for m in _messages(c)} == {"/tf_static"}


def test_series_rejects_bad_input(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "x.mcap") as w:
        frames = [("a", "b")]
        with pytest.raises(LogWriteError, match=r"/tf: expected transforms \(2, 1, 4, 4\)"):
            w.encode_tf_series([1, 2], frames, np.zeros((2, 2, 4, 4)))
        bad = np.tile(np.eye(4), (1, 1, 1, 1))
        bad[0, 0, 0, 3] = np.nan
        with pytest.raises(LogWriteError, match=r"/tf: message 0: a->b: matrix: not finite"):
            w.encode_tf_series([1], frames, bad)
        with pytest.raises(LogWriteError, match=r"/tf: message 1: a->b: rotation: zero"):
            w.encode_tf_series([1, 2], frames, np.array([[[0, 0, 0, 0, 0, 0, 1.0]],
                                                         [[0, 0, 0, 0, 0, 0, 0.0]]]))
        with pytest.raises(LogWriteError, match="1 log times for 2 stamps"):
            w.encode_tf_series([1, 2], frames, np.tile(np.eye(4), (2, 1, 1, 1)),
                               log_times_ns=[1])
