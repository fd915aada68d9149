"""``record``: contents of a simulated log, and the same seed giving the same bytes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hri_tools.logs import schemas as sch
from hri_tools.logs.reader import LogReader
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.kinect import look_at_pose
from hri_tools.sim.record import parse_resolution, record
from hri_tools.sim.scenarios import load_scenario

DUR = 0.4


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec")
    a = record("sim1", d / "a.mcap", duration=DUR, seed=7)
    b = record("sim1", d / "b.mcap", duration=DUR, seed=7)
    c = record("sim1", d / "c.mcap", duration=DUR, seed=8)
    return a, b, c


def test_same_seed_same_bytes_other_seed_other_noise(logs):
    a, b, c = logs
    assert a.path.read_bytes() == b.path.read_bytes()
    with LogReader(a.path) as ra, LogReader(c.path) as rc:
        da = [f.array.copy() for f in ra.images(sch.DEPTH_TOPIC)]
        dc = [f.array.copy() for f in rc.images(sch.DEPTH_TOPIC)]
        assert any((x != y).any() for x, y in zip(da, dc, strict=True))
        # the noise is only the sensor's: the robot moves the same
        np.testing.assert_array_equal(ra.joint_states().position, rc.joint_states().position)


def test_topics_rates_and_stamps(logs):
    a = logs[0]
    assert a.frames == 13 and a.joint_states == 41  # 30 Hz and 100 Hz over 0.4 s, both ends
    with LogReader(a.path) as r:
        counts = {t: i.count for t, i in r.topics.items()}
        for topic in (sch.DEPTH_TOPIC, sch.DEPTH_INFO_TOPIC, sch.RGB_TOPIC, sch.RGB_INFO_TOPIC,
                      sch.GT_LABELS_TOPIC, sch.GT_CAMERA_POSE_TOPIC,
                      sch.GT_RGB_CAMERA_POSE_TOPIC):
            assert counts[topic] == 13, topic
        assert counts[sch.JOINT_STATES_TOPIC] == counts[sch.TF_TOPIC] == 41
        assert counts[sch.GT_OBSTACLES_TOPIC] == 41 and counts[sch.TF_STATIC_TOPIC] == 1
        stamps = [f.stamp_ns for f in r.images(sch.DEPTH_TOPIC)]
        # the first 2 ms plant step at or after k/30 s
        assert stamps == [int(np.ceil(k / 30 / 0.002 - 1e-9)) * 2_000_000 for k in range(13)]
        assert [f.stamp_ns for f in r.labels()] == stamps
        js = r.joint_states()
        np.testing.assert_array_equal(js.stamps_ns, np.arange(41) * 10_000_000)


def test_ground_truth_and_metadata(logs, robot):
    a = logs[0]
    sc = load_scenario("sim1")
    with LogReader(a.path) as r:
        meta = r.hri_metadata
        assert meta["source"] == "sim" and meta["scenario"] == "sim1" and meta["seed"] == "7"
        assert json.loads(meta["task"])["type"] == "waypoints"
        assert float(meta["duration"]) == DUR
        labels = json.loads(meta["labels"])
        assert labels["1"] == "base_link" and labels["1000"] == "static_upper"
        assert json.loads(meta["obstacles"]) == ["static_upper", "static_lower", "moving"]
        T_bd = look_at_pose(sc.camera["position"], sc.camera["look_at"])
        gt = r.poses(sch.GT_CAMERA_POSE_TOPIC)
        np.testing.assert_allclose(gt.poses[0], T_bd, atol=1e-9)
        tf = r.tf_static()
        T_bc = tf[(sch.BASE_FRAME, sch.RGB_FRAME)]
        T_cd = tf[(sch.RGB_FRAME, sch.DEPTH_FRAME)]
        np.testing.assert_allclose(T_bc @ T_cd, T_bd, atol=1e-9)
        np.testing.assert_allclose(T_cd[:3, 3], [0.025, 0, 0])
        cam = r.image_camera(sch.DEPTH_TOPIC).camera
        assert (cam.width, cam.height, cam.fx, cam.cx) == (320, 240, 287.9, 157.25)
        # /tf link poses are the model's FK of the logged joint states
        js = r.joint_states()
        _, tf0 = next(r.decoded(sch.TF_TOPIC))
        poses = robot.link_poses(js.position[0])
        for tr in tf0:
            np.testing.assert_allclose(tr.T, poses[tr.child], atol=1e-9)
        # obstacle poses follow the scenario's paths
        stamp, frame_id, obs = r.pose_arrays()[-1]
        assert frame_id == sch.BASE_FRAME
        for o, T in zip(sc.build_obstacles(), obs, strict=True):
            np.testing.assert_allclose(T[:3, 3], o.path.position(stamp / 1e9), atol=1e-6)


def test_no_rgb_and_resolution(tmp_path):
    r = record("exp1", tmp_path / "x.mcap", duration=0.1, rgb=False, resolution=(640, 480))
    with LogReader(r.path) as lr:
        assert sch.RGB_TOPIC not in lr.topics and sch.RGB_INFO_TOPIC not in lr.topics
        f = next(lr.images(sch.DEPTH_TOPIC))
        assert f.array.shape == (480, 640)
        lab = next(lr.labels()).array
        assert lab.shape == (480, 640) and 0 < lab.max() < 1000  # the operator is not in view yet
        assert lr.image_camera().camera.fx == pytest.approx(575.8)
    assert parse_resolution("640x480") == (640, 480)
    with pytest.raises(ScenarioError, match="320x240 or 640x480"):
        parse_resolution("800x600")
    with pytest.raises(ScenarioError, match="duration must be positive"):
        record("sim1", tmp_path / "y.mcap", duration=0.0)
