"""Bulk-encoded series (``cdr_series``) are byte for byte what rosbags serialises and
each ``ControlStatus`` field, decoded by name, holds its own value; the writer's latched
topics carry rosbag2's transient-local QoS; the robot's TF tree, read back with the
``mcap`` reader, composes to pybullet's FK (the stand-in and the Panda)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pybullet_data
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from scipy.spatial.transform import Rotation

from hri_tools.config import RobotConfig
from hri_tools.control.status import FLAGS
from hri_tools.logs import LogWriter, schemas
from hri_tools.logs import cdr_encode as cdr
from hri_tools.logs import cdr_series as cs
from hri_tools.logs.errors import LogWriteError
from hri_tools.robot import load_robot

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the helper beside this file
from bullet_link_frames import BulletFrames

PANDA = "franka_panda/panda.urdf"


def _typestore():
    ts = get_typestore(Stores.ROS2_HUMBLE)
    own = schemas.SCHEMAS[schemas.CONTROL_STATUS].split("=" * 80 + "\n")[0]
    ts.register(get_types_from_msg(own, schemas.CONTROL_STATUS))
    return ts


def _columns(m: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    cols = {n: rng.normal(size=m) for n in cs.STATUS_SCALARS}
    cols["d_ee_cloud_m"][0] = np.nan
    cols["waypoint"] = rng.integers(-1, 5, m)
    cols.update(cs.status_flag_columns(rng.integers(0, 1024, m)))
    cols["qdot_cmd"] = rng.normal(size=(m, 3))
    cols["clearance_m"] = rng.normal(size=(m, 2))
    return cols


def test_control_status_rows_are_what_rosbags_serialises():
    ts = _typestore()
    rng = np.random.default_rng(0)
    lay = cs.control_status_layout("base_link", ["a", "bb", "ccc"], ["s1", "s22"])
    stamps = np.array([0, 1, 1_500_000_007, 2**31 * 10**9 - 1])
    rows = lay.encode(stamps, _columns(len(stamps), rng))
    for k, row in enumerate(rows):
        msg = ts.deserialize_cdr(bytes(row), schemas.CONTROL_STATUS)
        assert bytes(ts.serialize_cdr(msg, schemas.CONTROL_STATUS)) == bytes(row)
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamps[k]
        assert list(msg.joint_names) == ["a", "bb", "ccc"]
        for name, bit in cs.STATUS_FLAGS:
            assert getattr(msg, name) == bool(msg.status & bit)


def _distinct_status(m: int) -> dict[str, np.ndarray]:
    """Columns of m messages in which no two fields share a value (scalar i of message
    k: 1000 (i + 1) + k + 0.25) and message k sets flag k alone."""
    cols: dict[str, np.ndarray] = {
        n: 1000.0 * (i + 1) + np.arange(m) + 0.25 for i, n in enumerate(cs.STATUS_SCALARS)}
    cols["waypoint"] = np.arange(m) - 1
    cols.update(cs.status_flag_columns(np.array([int(f) for f in FLAGS[:m]])))
    cols["qdot_cmd"] = 0.5 + 10.0 * np.arange(m)[:, None] + np.arange(3)
    cols["clearance_m"] = -0.5 - 10.0 * np.arange(m)[:, None] - np.arange(2)
    return cols


def _check_status(msg, k: int, cols: dict[str, np.ndarray], stamp_ns: int) -> None:
    """Message ``msg`` (decoded by name from the schema text) holds row k of ``cols``:
    every field, compared by its name, and no field left unchecked."""
    checked = {"header", *cs.STATUS_SCALARS, "waypoint", "status",
               *(f.name.lower() for f in FLAGS), "joint_names", "qdot_cmd",
               "segment_names", "clearance_m"}
    own = schemas.SCHEMAS[schemas.CONTROL_STATUS].split("=" * 80)[0]
    assert {ln.split()[1] for ln in own.splitlines() if ln and ln[0] != "#"} == checked
    assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamp_ns
    assert msg.header.frame_id == "base_link"
    for name in cs.STATUS_SCALARS:
        assert getattr(msg, name) == cols[name][k], name
    assert msg.waypoint == k - 1 and msg.status == int(FLAGS[k])
    for flag in FLAGS:  # the control enum's names and bits, not cdr_series' table
        assert getattr(msg, flag.name.lower()) is (flag == FLAGS[k]), flag.name
    assert list(msg.joint_names) == ["a", "bb", "ccc"]
    assert list(msg.segment_names) == ["s1", "s22"]
    np.testing.assert_array_equal(msg.qdot_cmd, cols["qdot_cmd"][k])
    np.testing.assert_array_equal(msg.clearance_m, cols["clearance_m"][k])


def test_control_status_fields_hold_their_own_values(tmp_path):
    """A swap of two fields in the layout (same types, same bytes per message) shows:
    each field, decoded by name by rosbags' typestore and by mcap_ros2 from the schema
    text, holds the value given under its name."""
    ts = _typestore()
    m = len(FLAGS)
    cols = _distinct_status(m)
    stamps = 1_000_000_007 * np.arange(1, m + 1)
    lay = cs.control_status_layout("base_link", ["a", "bb", "ccc"], ["s1", "s22"])
    for k, row in enumerate(lay.encode(stamps, cols)):
        _check_status(ts.deserialize_cdr(bytes(row), schemas.CONTROL_STATUS), k, cols,
                      int(stamps[k]))
    path = tmp_path / "s.mcap"
    with LogWriter(path) as w:
        w.write_encoded(cs.series("/replay/control_status", lay, stamps, cols))
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = [dec for _, _, _, dec in reader.iter_decoded_messages(log_time_order=True)]
    assert len(decoded) == m
    for k, msg in enumerate(decoded):
        _check_status(msg, k, cols, int(stamps[k]))


def test_joint_state_and_pose_rows_equal_the_message_encoders():
    lay = cs.joint_state_layout(["j1", "j2", "j3"], velocity=True)
    q, qd = np.array([[0.1, -2.0, 3.5]]), np.array([[1.0, 2.0, -3.0]])
    row = lay.encode(np.array([123]), {"position": q, "velocity": qd})[0]
    ref = cdr.joint_state(123, cdr.names(["j1", "j2", "j3"]), q[0], qd[0], np.zeros(0))
    assert bytes(row) == b"".join(bytes(p) for p in ref.parts)
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, 3.0]
    pose = np.array([[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]])
    row = cs.pose_stamped_layout("base_link").encode(np.array([5]), {"pose": pose})[0]
    assert bytes(row) == b"".join(bytes(p) for p in cdr.pose_stamped(5, "base_link", T).parts)


def test_series_refuses_bad_shapes_and_stamps():
    lay = cs.pose_stamped_layout("base_link")
    with pytest.raises(LogWriteError, match="pose"):
        lay.encode(np.array([0, 1]), {"pose": np.zeros((2, 6))})
    with pytest.raises(LogWriteError, match="stamp"):
        lay.encode(np.array([-1]), {"pose": np.zeros((1, 7))})
    with pytest.raises(LogWriteError, match="status"):
        cs.status_flag_columns(np.array([-1]))


def test_latched_topics_carry_transient_local_qos(tmp_path):
    model = load_robot()
    path = tmp_path / "r.mcap"
    with LogWriter(path) as w:
        w.write_robot(0, model)
        w.write_robot_state(10, model, np.zeros(model.n))
        w.write_string("/note", 10, "hello")
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        channels = {c.topic: c for c in reader.get_summary().channels.values()}
        msgs = {ch.topic: dec for _, ch, _, dec in reader.iter_decoded_messages()}
    for topic in ("/robot_description", "/tf_static"):
        [qos] = parse_qos(channels[topic].metadata["offered_qos_profiles"])
        assert qos.durability.name == "TRANSIENT_LOCAL" and qos.depth == 1
    assert channels["/note"].metadata == {} and channels["/tf"].metadata == {}
    assert msgs["/note"].data == "hello" and "<robot" in msgs["/robot_description"].data
    with LogWriter(tmp_path / "s.mcap") as w:
        w.write_string("/x", 0, "a")
        with pytest.raises(LogWriteError, match="not latched"):
            w.write_string("/x", 1, "b", latched=True)


def _robot(name: str):
    if name == "stand_in":
        return load_robot()
    return load_robot(RobotConfig(urdf=str(Path(pybullet_data.getDataPath()) / PANDA)))


@pytest.mark.parametrize("robot", ["stand_in", "panda"])
def test_robot_tf_tree_is_pybullets_fk(robot, tmp_path):
    """write_robot + write_robot_state, read back with the mcap reader and mcap_ros2's
    decoder: each URDF link has one parent and the TF chain from the root composes to
    pybullet's URDF link frame at the logged joint positions (revolute and, on the
    Panda's fingers, prismatic joints)."""
    model = _robot(robot)
    rng = np.random.default_rng(1)
    q = rng.uniform(np.maximum(model.lower, -2), np.minimum(model.upper, 2), (3, model.n))
    path = tmp_path / "r.mcap"
    with LogWriter(path) as w:
        w.write_robot(0, model)
        for k, qk in enumerate(q):
            w.write_robot_state(10 * (k + 1), model, qk)
    static: dict[str, tuple[str, np.ndarray]] = {}
    moving: dict[int, dict[str, tuple[str, np.ndarray]]] = {}
    states = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, ch, _, dec in reader.iter_decoded_messages(log_time_order=True):
            if ch.topic == "/joint_states":
                states.append(dec)
                continue
            for ts in getattr(dec, "transforms", ()):
                t = ts.header.stamp.sec * 10**9 + ts.header.stamp.nanosec
                edges = static if ch.topic == "/tf_static" else moving.setdefault(t, {})
                assert ts.child_frame_id not in static and ts.child_frame_id not in edges
                tr, r = ts.transform.translation, ts.transform.rotation
                E = np.eye(4)
                E[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
                E[:3, 3] = [tr.x, tr.y, tr.z]
                edges[ts.child_frame_id] = (ts.header.frame_id, E)
    assert len(states) == len(q)
    bullet = BulletFrames(model.description.source)
    try:
        for js in states:
            t = js.header.stamp.sec * 10**9 + js.header.stamp.nanosec
            ref = bullet.frames(dict(zip(js.name, js.position, strict=True)))
            edges = static | moving[t]
            assert set(edges) | {bullet.root} == set(ref)
            for link, P in ref.items():
                X, f = np.eye(4), link
                while f != bullet.root:
                    parent, E = edges[f]
                    X, f = E @ X, parent
                # pybullet rounds its frames to ~3e-7
                np.testing.assert_allclose(X, P, atol=1e-6, err_msg=f"{robot} {t} {link}")
    finally:
        bullet.close()


def test_string_message_is_what_rosbags_serialises():
    ts = get_typestore(Stores.ROS2_HUMBLE)
    for text in ("", "a", "<robot name='é'/>\n" * 3):
        ours = b"".join(bytes(p) for p in cdr.string_message(text).parts)
        msg = ts.types["std_msgs/msg/String"](data=text)
        assert bytes(ts.serialize_cdr(msg, "std_msgs/msg/String")) == ours
