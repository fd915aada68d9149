"""Logs written by hri are read back by rosbags' AnyReader and by the plain mcap reader,
every message decoding to the values written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from hri_tools.geometry import quaternion
from hri_tools.robot import joint_names


def _T(position: object, orientation: object) -> np.ndarray:
    M = np.eye(4)
    q = np.array([orientation.w, orientation.x, orientation.y, orientation.z])  # type: ignore[attr-defined]
    M[:3, :3] = quaternion.to_matrix(q)
    M[:3, 3] = [position.x, position.y, position.z]  # type: ignore[attr-defined]
    return M


def _check(topic: str, msg: object, stamp: int, exp: object, seen: dict[str, int]) -> None:
    """Compare one decoded message (rosbags or mcap_ros2 objects) with what was written."""
    k = seen.get(topic, 0)
    seen[topic] = k + 1
    st = msg.header.stamp if hasattr(msg, "header") else None  # type: ignore[attr-defined]
    if st is not None:
        assert st.sec * 10**9 + st.nanosec == stamp, topic
    if topic in ("/camera/depth/image_raw", "/camera/rgb/image_raw", "/ground_truth/labels"):
        key = {"/camera/depth/image_raw": "depth", "/camera/rgb/image_raw": "rgb",
               "/ground_truth/labels": "labels"}[topic]
        t, a = getattr(exp, key)[k]
        assert t == stamp
        assert msg.encoding == ("rgb8" if key == "rgb" else "16UC1")  # type: ignore[attr-defined]
        assert (msg.height, msg.width) == a.shape[:2]  # type: ignore[attr-defined]
        assert bytes(msg.data) == a.tobytes()  # type: ignore[attr-defined]
    elif topic == "/joint_states":
        t, q, qd = exp.joints[k]  # type: ignore[attr-defined]
        assert t == stamp
        np.testing.assert_array_equal(np.asarray(msg.position), q)  # type: ignore[attr-defined]
        np.testing.assert_array_equal(np.asarray(msg.velocity), qd)  # type: ignore[attr-defined]
        assert list(msg.name) == joint_names()  # type: ignore[attr-defined]
    elif topic == "/tf":
        t, tfs = exp.tf[k]  # type: ignore[attr-defined]
        for tr, (p, c, M) in zip(msg.transforms, tfs, strict=True):  # type: ignore[attr-defined]
            assert (tr.header.frame_id, tr.child_frame_id) == (p, c)
            np.testing.assert_allclose(_T(tr.transform.translation, tr.transform.rotation), M,
                                       atol=1e-12)
    elif topic == "/tf_static":
        (tr,) = msg.transforms  # type: ignore[attr-defined]
        p, c, M = exp.tf_static[0]  # type: ignore[attr-defined]
        assert (tr.header.frame_id, tr.child_frame_id) == (p, c)
        np.testing.assert_allclose(_T(tr.transform.translation, tr.transform.rotation), M,
                                   atol=1e-12)
    elif topic == "/ground_truth/camera_pose":
        _, M = exp.camera_pose[k]  # type: ignore[attr-defined]
        np.testing.assert_allclose(_T(msg.pose.position, msg.pose.orientation), M, atol=1e-12)  # type: ignore[attr-defined]
    elif topic == "/ground_truth/obstacles":
        _, poses = exp.obstacles[k]  # type: ignore[attr-defined]
        for p, M in zip(msg.poses, poses, strict=True):  # type: ignore[attr-defined]
            np.testing.assert_allclose(_T(p.position, p.orientation), M, atol=1e-12)
    elif topic == "/calibration/target":
        _, tgt = exp.targets[k]  # type: ignore[attr-defined]
        assert msg.valid == tgt["valid"] and msg.reason == tgt["reason"]  # type: ignore[attr-defined]
        assert (msg.u, msg.v, msg.area) == (tgt["u"], tgt["v"], tgt["area"])  # type: ignore[attr-defined]
        assert bool(msg.has_position) == (tgt["position"] is not None)  # type: ignore[attr-defined]
        if tgt["position"] is not None:
            p = msg.position  # type: ignore[attr-defined]
            np.testing.assert_array_equal([p.x, p.y, p.z], tgt["position"])
    elif topic == "/filter/cloud":
        _, pts, lab = exp.clouds[k]  # type: ignore[attr-defined]
        assert [f.name for f in msg.fields] == ["x", "y", "z", "label"]  # type: ignore[attr-defined]
        data = np.frombuffer(bytes(msg.data), np.float32).reshape(-1, 4)  # type: ignore[attr-defined]
        np.testing.assert_array_equal(data[:, :3], pts)
        np.testing.assert_array_equal(data[:, 3], lab)
    elif topic.endswith("camera_info"):
        assert msg.distortion_model == "plumb_bob"  # type: ignore[attr-defined]
        assert list(msg.d) == [0.0] * 5  # type: ignore[attr-defined]
    else:
        raise AssertionError(f"unexpected topic {topic}")


def _expected_counts(exp: object) -> dict[str, int]:
    n = len(exp.depth)  # type: ignore[attr-defined]
    return {"/camera/depth/image_raw": n, "/camera/rgb/image_raw": n, "/ground_truth/labels": n,
            "/joint_states": len(exp.joints), "/tf": n, "/tf_static": 1,  # type: ignore[attr-defined]
            "/ground_truth/camera_pose": n, "/ground_truth/obstacles": n,
            "/calibration/target": n, "/filter/cloud": n, "/camera/depth/camera_info": 1,
            "/camera/rgb/camera_info": 1}


def test_rosbags_anyreader_decodes_every_message(sample_log: tuple[Path, object]) -> None:
    path, exp = sample_log
    seen: dict[str, int] = {}
    with AnyReader([path]) as reader:
        for conn, _t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec \
                if hasattr(msg, "header") else 0
            _check(conn.topic, msg, stamp, exp, seen)
        assert {c.topic: c.msgcount for c in reader.connections} == _expected_counts(exp)
    assert seen == _expected_counts(exp)


def test_mcap_reader_decodes_every_message(sample_log: tuple[Path, object]) -> None:
    path, exp = sample_log
    seen: dict[str, int] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        assert reader.get_header().profile == "ros2"
        for _schema, channel, message, msg in reader.iter_decoded_messages():
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec \
                if hasattr(msg, "header") else 0
            if channel.topic == "/camera/depth/image_raw":
                assert message.log_time == stamp + 5_000_000  # log time = receipt time
            _check(channel.topic, msg, stamp, exp, seen)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert seen == _expected_counts(exp)
    assert meta["hri"]["source"] == "test" and meta["hri"]["format_version"] == "1"
    assert meta["hri_recording"]["status"] == "complete"


def test_mcap_stream_reader_validates_data_section(sample_log: tuple[Path, object]) -> None:
    """The non-seeking reader walks every record and checks every chunk CRC."""
    from mcap.reader import NonSeekingReader

    path, exp = sample_log
    with open(path, "rb") as f:
        n = sum(1 for _ in NonSeekingReader(f, validate_crcs=True).iter_messages())
    assert n == sum(_expected_counts(exp).values())
