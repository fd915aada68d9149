"""Logs of any URDF robot (hri_tools.sim.urdf_log), read back with the official mcap
library and its ROS 2 decoder, checked against geometry computed here."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from hri_tools import config
from hri_tools.logs import schemas as sch
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.urdf_log import (
    CameraSpec,
    JointTrajectory,
    SphereObstacle,
    UrdfLogError,
    record_urdf_log,
    spheres_from_metadata,
)

ROOT = Path(__file__).resolve().parents[2]
PANDA = ROOT / "fixtures" / "panda.yaml"
Q_READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02, 0.02]
SPHERE = SphereObstacle(start=(0.7, 0.3, 0.6), velocity=(-0.2, -0.1, 0.0), radius=0.06,
                        name="ball")
CAMERA = CameraSpec(position=(1.2, 0.7, 0.9), look_at=(0.3, 0.0, 0.4), resolution=(160, 120),
                    rate_hz=10.0)


@pytest.fixture(scope="module")
def panda() -> config.Config:
    return config.load(PANDA)


def _record(cfg: config.Config, out: Path, **kw) -> Path:
    args = {"q": Q_READY, "obstacles": [SPHERE], "camera": CAMERA, "duration_s": 0.5}
    args.update(kw)
    return record_urdf_log(cfg, out, **args).path


def _decoded(path: Path) -> dict[str, list]:
    out: dict[str, list] = {}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, ros in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, ros))
    return out


def _metadata(path: Path) -> dict[str, str]:
    with path.open("rb") as f:
        for rec in make_reader(f).iter_metadata():
            if rec.name == sch.METADATA_NAME:
                return dict(rec.metadata)
    raise AssertionError("no hri metadata")


def _matrix(tr) -> np.ndarray:
    x, y, z, w = tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = [tr.translation.x, tr.translation.y, tr.translation.z]
    return T


def test_same_arguments_same_bytes(panda, tmp_path):
    a = _record(panda, tmp_path / "a.mcap", duration_s=0.3)
    b = _record(panda, tmp_path / "b.mcap", duration_s=0.3)
    assert a.read_bytes() == b.read_bytes()
    c = _record(panda, tmp_path / "c.mcap", duration_s=0.3,
                camera=CameraSpec(**{**CAMERA.__dict__, "noise": True}), seed=1)
    assert c.read_bytes() != a.read_bytes()


def test_topics_rates_and_truth(panda, tmp_path):
    path = _record(panda, tmp_path / "p.mcap")
    msgs = _decoded(path)
    assert len(msgs[sch.DEPTH_TOPIC]) == 6  # 0, 0.1, ..., 0.5 s
    assert len(msgs[sch.JOINT_STATES_TOPIC]) == 51  # 100 Hz
    js = msgs[sch.JOINT_STATES_TOPIC][10][1]
    assert list(js.name)[:7] == [f"panda_joint{i}" for i in range(1, 8)]
    np.testing.assert_array_equal(js.position, Q_READY)
    for t_ns, poses in msgs[sch.GT_OBSTACLES_TOPIC]:
        assert poses.header.frame_id == "panda_link0"
        c = poses.poses[0].position
        np.testing.assert_allclose([c.x, c.y, c.z], SPHERE.position(t_ns / 1e9), atol=1e-12)
    meta = _metadata(path)
    assert meta["source"] == "urdf_log" and meta["base_frame"] == "panda_link0"
    assert spheres_from_metadata(meta) == [SPHERE]
    assert json.loads(meta["labels"])["1000"] == "ball"


def test_depth_lies_on_the_sphere_and_robot(panda, tmp_path):
    """Pixels labelled as the sphere, back-projected with the log's camera_info and
    /tf_static, lie on the sphere's surface (mm rounding, the renderer's tessellation)."""
    path = _record(panda, tmp_path / "p.mcap")
    msgs = _decoded(path)
    (_, tf), = msgs[sch.TF_STATIC_TOPIC]
    edges = {(t.header.frame_id, t.child_frame_id): _matrix(t.transform) for t in tf.transforms}
    T_bd = edges[("panda_link0", sch.DEPTH_FRAME)]
    assert list(edges) == [("panda_link0", sch.DEPTH_FRAME)]
    np.testing.assert_allclose(T_bd, CAMERA.pose(), atol=1e-12)
    info = msgs[sch.DEPTH_INFO_TOPIC][0][1]
    K = np.array(info.k).reshape(3, 3)
    checked = 0
    for (t_ns, img), (_, lab) in zip(msgs[sch.DEPTH_TOPIC], msgs[sch.GT_LABELS_TOPIC],
                                     strict=True):
        assert img.encoding == "16UC1" and (img.width, img.height) == (160, 120)
        z = np.frombuffer(img.data, dtype=np.uint16).reshape(120, 160) / 1000.0
        labels = np.frombuffer(lab.data, dtype=np.uint16).reshape(120, 160)
        assert np.count_nonzero((labels >= 1) & (labels < 1000)) > 500  # the robot is seen
        v, u = np.nonzero((labels == 1000) & (z > 0))
        rays = np.linalg.solve(K, np.vstack([u, v, np.ones_like(u)]).astype(float))
        pts = (T_bd[:3, :3] @ (rays * z[v, u]) + T_bd[:3, 3:]).T
        gap = np.abs(np.linalg.norm(pts - SPHERE.position(t_ns / 1e9), axis=1) - SPHERE.radius)
        assert len(gap) > 20 and np.percentile(gap, 95) < 0.004
        checked += 1
    assert checked == 6


def test_joint_trajectory_is_followed(panda, tmp_path):
    q1 = list(Q_READY)
    q1[0] = 0.5
    traj = JointTrajectory(times_s=[0.0, 0.4], positions=[Q_READY, q1])
    msgs = _decoded(_record(panda, tmp_path / "t.mcap", q=traj, obstacles=[]))
    by_t = {t: m for t, m in msgs[sch.JOINT_STATES_TOPIC]}
    np.testing.assert_allclose(by_t[200_000_000].position[0], 0.25, atol=1e-12)
    np.testing.assert_allclose(by_t[200_000_000].velocity[0], 1.25, atol=1e-12)
    np.testing.assert_allclose(by_t[500_000_000].position[0], 0.5, atol=1e-12)
    assert sch.GT_OBSTACLES_TOPIC not in msgs


@pytest.mark.parametrize("kw, field, message", [
    ({"q": [0.0] * 7}, "q", "expected 9 values"),
    ({"q": [0.0, 0, 0, 0.5, 0, 1.0, 0, 0, 0]}, "q", "panda_joint4 leaves its limits"),
    ({"q": [float("nan"), *Q_READY[1:]]}, "q", "finite"),
    ({"q": JointTrajectory([0.0, 0.0], [Q_READY, Q_READY])}, "q.times_s", "increasing"),
    ({"rate_hz": 333.0}, "rate_hz", "does not divide"),
    ({"duration_s": 0.0}, "duration_s", "must be positive"),
    ({"camera": CameraSpec(rate_hz=0.0)}, "camera.rate_hz", "must be positive"),
    ({"camera": CameraSpec(resolution=(0, 240))}, "camera.resolution", "1 .. 4096"),
    ({"obstacles": [SPHERE, SphereObstacle((0, 0, 1), radius=0.0)]}, "obstacles[1].radius",
     "must be in"),
    ({"obstacles": [SphereObstacle((0, 0))]}, "obstacles[0].start", "3 finite numbers"),
    ({"obstacles": [SPHERE, SPHERE]}, "obstacles", "names must be unique"),
])
def test_bad_arguments_name_the_field(panda, tmp_path, kw, field, message):
    with pytest.raises(UrdfLogError, match=message) as err:
        _record(panda, tmp_path / "x.mcap", **kw)
    assert err.value.field == field and isinstance(err.value, ScenarioError)
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.parametrize(("spheres", "field"), [
    ("not json", "metadata.spheres"),
    ('[{"start": [0, 0, 1], "velocity": [0, 0, 0], "name": "b"}]', "metadata.spheres"),
    ('[{"start": [0, 0, 1], "velocity": [0, 0, 0], "radius": NaN, "name": "b"}]',
     "metadata.spheres: obstacles[0].radius"),
    ('[{"start": [0, "inf", 1], "velocity": [0, 0, 0], "radius": 0.1, "name": "b"}]',
     "metadata.spheres: obstacles[0].start"),
])
def test_unreadable_or_non_finite_spheres_in_our_metadata_are_refused(spheres, field):
    """A log that says it is ours gets its spheres checked as record_urdf_log checks
    them; another source's log has none (None), never an error."""
    with pytest.raises(ScenarioError) as err:
        spheres_from_metadata({"source": "urdf_log", "spheres": spheres})
    assert err.value.field == field
    assert spheres_from_metadata({"source": "sim", "spheres": spheres}) is None
