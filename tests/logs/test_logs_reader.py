"""LogReader: every topic type reads back as written; views, ranges, selection, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from hri_tools.logs import LogError, LogReader, LogTopicError, LogWriter
from hri_tools.logs import cdr_encode as cdr
from hri_tools.logs import schemas as sch


def test_topics_counts_times_metadata(sample_log) -> None:  # type: ignore[no-untyped-def]
    path, exp = sample_log
    with LogReader(path) as r:
        n = len(exp.depth)
        assert r.topics["/camera/depth/image_raw"].count == n
        assert r.topics["/joint_states"].count == len(exp.joints)
        assert r.topics["/calibration/target"].type == "hri_msgs/msg/TargetObservation"
        assert r.message_count == sum(t.count for t in r.topics.values())
        assert r.start_ns == 0
        assert r.end_ns == max(exp.joints[-1][0], exp.depth[-1][0] + 5_000_000)
        assert r.profile == "ros2"
        assert r.hri_metadata["scenario"] == "unit"
        assert r.metadata["hri_recording"]["status"] == "complete"


def test_every_topic_round_trips(sample_log, logkit) -> None:  # type: ignore[no-untyped-def]
    path, exp = sample_log
    with LogReader(path) as r:
        frames = list(r.frames())
        assert [f.stamp_ns for f in frames] == [t for t, _ in exp.depth]
        for f, (t, d) in zip(frames, exp.depth, strict=True):
            np.testing.assert_array_equal(f.depth_mm, d)
            assert f.log_time_ns == t + 5_000_000 and f.frame_id == "camera_depth_optical_frame"
        for name, want in (("/camera/rgb/image_raw", exp.rgb), ("/ground_truth/labels",
                                                                exp.labels)):
            got = list(r.images(name))
            assert len(got) == len(want)
            for img, (t, a) in zip(got, want, strict=True):
                assert img.stamp_ns == t
                np.testing.assert_array_equal(img.array, a)
        assert r.image_camera().camera == logkit.DEPTH_CAM
        assert r.image_camera("/camera/rgb/image_raw").camera == logkit.RGB_CAM
        traj = r.joint_states()
        assert traj.names == tuple(logkit.NAMES)
        np.testing.assert_array_equal(traj.stamps_ns, [t for t, _, _ in exp.joints])
        np.testing.assert_array_equal(traj.position, [q for _, q, _ in exp.joints])
        np.testing.assert_array_equal(traj.velocity, [v for _, _, v in exp.joints])
        static = r.tf_static()
        (p, c, M), = exp.tf_static
        np.testing.assert_allclose(static[(p, c)], M, atol=1e-12)
        for got, (_, tfs) in zip(r.tf(), exp.tf, strict=True):
            for tr, (p, c, M) in zip(got, tfs, strict=True):
                assert (tr.parent, tr.child) == (p, c)
                np.testing.assert_allclose(tr.T, M, atol=1e-12)
        poses = r.poses()
        assert poses.frame_id == "base_link"
        np.testing.assert_allclose(poses.poses, [M for _, M in exp.camera_pose], atol=1e-12)
        for (t, frame, got), (t2, want) in zip(r.pose_arrays(), exp.obstacles, strict=True):
            assert (t, frame) == (t2, "base_link")
            np.testing.assert_allclose(got, want, atol=1e-12)
        for obs, (t, want) in zip(r.target_observations(), exp.targets, strict=True):
            assert (obs.stamp_ns, obs.valid, obs.reason) == (t, want["valid"], want["reason"])
            assert (obs.u, obs.v, obs.area) == (want["u"], want["v"], want["area"])
            if want["position"] is None:
                assert obs.position is None
            else:
                np.testing.assert_array_equal(obs.position, want["position"])
        for pc, (t, pts, lab) in zip(r.pointclouds("/filter/cloud"), exp.clouds, strict=True):
            assert pc.stamp_ns == t
            np.testing.assert_array_equal(pc.points, pts)
            np.testing.assert_array_equal(pc.fields["label"], lab)


def test_depth_frames_are_views_not_copies(sample_log) -> None:  # type: ignore[no-untyped-def]
    path, _ = sample_log
    with LogReader(path) as r:
        f = next(r.frames())
        assert not f.depth_mm.flags.owndata and not f.depth_mm.flags.writeable
        assert f.depth_mm.dtype == np.uint16 and f.depth_mm.base is not None
        with pytest.raises(ValueError, match="read-only"):
            f.depth_mm[0, 0] = 1


def test_time_range_and_topic_selection(sample_log) -> None:  # type: ignore[no-untyped-def]
    path, exp = sample_log
    with LogReader(path) as r:
        lo, hi = exp.depth[2][0] + 5_000_000, exp.depth[6][0] + 5_000_000  # log times
        got = [f.stamp_ns for f in r.frames(start_ns=lo, end_ns=hi)]
        assert got == [t for t, _ in exp.depth[2:6]]
        assert all(f.matched for f in r.frames(start_ns=lo, end_ns=hi))
        topics = {info.topic for info, _ in r.messages(["/tf", "/joint_states"])}
        assert topics == {"/tf", "/joint_states"}
        ts = [m.log_time for _, m in r.messages(start_ns=lo, end_ns=hi)]
        assert ts == sorted(ts) and min(ts) >= lo and max(ts) < hi
    with open(path, "rb") as f:  # the same messages as the mcap reader's range query
        ref = [m.log_time for _, _, m in make_reader(f).iter_messages(
            starting_at=lo, ending_before=hi)]
    assert ts == ref


def test_out_of_order_log_times_come_back_sorted(tmp_path: Path) -> None:
    out = tmp_path / "x.mcap"
    rng = np.random.default_rng(5)
    times = rng.permutation(400) * 1000
    with LogWriter(out, chunk_size=2_000) as w:  # many overlapping chunks
        for t in times:
            w.write_pose("/p", int(t), "base_link", np.eye(4))
    with LogReader(out) as r:
        got = [m.log_time for _, m in r.messages()]
        assert len(r.index.chunk_indexes) > 10
    assert got == sorted(times.tolist())


def test_errors_name_the_file_and_topic(sample_log, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path, _ = sample_log
    with pytest.raises(LogError, match="no such log file"):
        LogReader(tmp_path / "missing.mcap")
    with LogReader(path) as r:
        with pytest.raises(LogTopicError, match="no topic /nope"):
            r.topic("/nope")
        with pytest.raises(LogTopicError, match="is sensor_msgs/msg/JointState, expected"):
            list(r.images("/joint_states"))
        with pytest.raises(LogTopicError, match="no topic"):
            r.camera_info("/camera/ir/camera_info")


def _image_log(path: Path, encoding: str, with_info: bool) -> None:
    with LogWriter(path) as w:
        if with_info:
            from hri_tools.geometry import PinholeCamera

            w.write_camera_info(0, PinholeCamera(4, 3, 5, 5, 2, 1), sch.DEPTH_FRAME,
                                sch.DEPTH_INFO_TOPIC)
        a = np.zeros((3, 4), np.uint16 if encoding == "16UC1" else np.uint8)
        w._write(sch.DEPTH_TOPIC, sch.IMAGE, 0, None, cdr.image, 0, sch.DEPTH_FRAME, a,
                 encoding)


@pytest.mark.parametrize(("encoding", "pattern"), [("yuv422", "unknown depth encoding"),
                                                   ("mono8", "is not 16UC1 millimetres")])
def test_bad_depth_encoding(tmp_path: Path, encoding: str, pattern: str) -> None:
    _image_log(tmp_path / "x.mcap", encoding, with_info=True)
    with LogReader(tmp_path / "x.mcap") as r, pytest.raises(LogTopicError, match=pattern):
        list(r.frames(joints_topic=None))


def test_image_topic_without_camera_info(tmp_path: Path) -> None:
    _image_log(tmp_path / "x.mcap", "16UC1", with_info=False)
    with LogReader(tmp_path / "x.mcap") as r:
        with pytest.raises(LogTopicError, match="has no camera_info"):
            list(r.frames(joints_topic=None))
        with pytest.raises(LogTopicError, match="has no camera_info"):
            r.image_camera()
        assert len(list(r.frames(joints_topic=None, require_camera_info=False))) == 1
