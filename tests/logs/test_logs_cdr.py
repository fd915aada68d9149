"""The hand-written CDR encoders match rosbags' serialiser byte for byte; decoders invert them."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from hri_tools.geometry import quaternion
from hri_tools.logs import cdr_decode as dec
from hri_tools.logs import cdr_encode as enc
from hri_tools.logs import cdr_tf
from hri_tools.logs import schemas as sch

TS = get_typestore(Stores.ROS2_HUMBLE)
T = TS.types


def _joined(buf: enc.CdrBuffer) -> bytes:
    data = b"".join(bytes(p) for p in buf.parts)
    assert len(data) == buf.size
    return data


def _header(stamp_ns: int, frame: str) -> object:
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9),
        frame_id=frame)


def _ros_pose(M: np.ndarray) -> object:
    q = quaternion.from_matrix(M[:3, :3])
    return T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=M[0, 3], y=M[1, 3], z=M[2, 3]),
        orientation=T["geometry_msgs/msg/Quaternion"](x=q[1], y=q[2], z=q[3], w=q[0]))


@pytest.mark.parametrize("frame", ["", "a", "ab", "abc", "camera_depth_optical_frame"])
@pytest.mark.parametrize(("encoding", "shape", "dtype"),
                         [("16UC1", (5, 7), np.uint16), ("rgb8", (3, 5, 3), np.uint8)])
def test_image_matches_rosbags(frame: str, encoding: str, shape: tuple, dtype: type) -> None:
    a = np.arange(int(np.prod(shape)), dtype=dtype).reshape(shape)
    ours = _joined(enc.image(1_500_000_123, frame, a, encoding))
    ref = T[sch.IMAGE](header=_header(1_500_000_123, frame), height=shape[0], width=shape[1],
                       encoding=encoding, is_bigendian=0, step=a.nbytes // shape[0],
                       data=np.frombuffer(a.tobytes(), np.uint8))
    assert ours == bytes(TS.serialize_cdr(ref, sch.IMAGE))
    msg = dec.image(ours)
    assert (msg.stamp_ns, msg.frame_id, msg.encoding) == (1_500_000_123, frame, encoding)
    assert bytes(msg.data) == a.tobytes()


@pytest.mark.parametrize("frame", ["x", "camera_rgb_optical_frame"])
def test_camera_info_matches_rosbags(frame: str) -> None:
    K = np.array([[525.0, 0, 319.5], [0, 526.0, 239.5], [0, 0, 1]])
    P = np.hstack([K, np.zeros((3, 1))])
    ours = _joined(enc.camera_info(42, frame, 640, 480, K, P, np.zeros(5)))
    roi = T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                do_rectify=False)
    ref = T[sch.CAMERA_INFO](header=_header(42, frame), height=480, width=640,
                             distortion_model="plumb_bob", d=np.zeros(5), k=K.ravel(),
                             r=np.eye(3).ravel(), p=P.ravel(), binning_x=0, binning_y=0, roi=roi)
    assert ours == bytes(TS.serialize_cdr(ref, sch.CAMERA_INFO))
    msg = dec.camera_info(ours)
    np.testing.assert_array_equal(msg.K, K)
    np.testing.assert_array_equal(msg.P, P)
    assert (msg.width, msg.height, msg.distortion_model) == (640, 480, "plumb_bob")


@pytest.mark.parametrize("with_velocity", [True, False])
@pytest.mark.parametrize("names", [["a"], ["waist", "arm_left_joint_1_s", "xy"]])
def test_joint_state_matches_rosbags(names: list[str], with_velocity: bool) -> None:
    n = len(names)
    q = np.linspace(-1, 1, n)
    v = np.linspace(2, 3, n) if with_velocity else np.zeros(0)
    ours = _joined(enc.joint_state(7 * 10**9 + 5, enc.names(names), q, v, np.zeros(0)))
    ref = T[sch.JOINT_STATE](header=_header(7 * 10**9 + 5, ""), name=names, position=q,
                             velocity=v, effort=np.zeros(0))
    assert ours == bytes(TS.serialize_cdr(ref, sch.JOINT_STATE))
    cache: dict = {}
    for _ in range(2):  # second time through the names cache
        msg = dec.joint_state(ours, cache)
        assert msg.names == tuple(names)
        np.testing.assert_array_equal(msg.position, q)
        np.testing.assert_array_equal(msg.velocity, v)


def test_tf_pose_posearray_match_rosbags(logkit) -> None:  # type: ignore[no-untyped-def]
    Ms = [logkit.pose(i) for i in range(3)]
    trs = [("base_link", f"c{i}" * (i + 1), M) for i, M in enumerate(Ms)]
    ours = bytes(cdr_tf.tf_message([99] * len(trs), trs))
    ref = T[sch.TF_MESSAGE](transforms=[
        T["geometry_msgs/msg/TransformStamped"](
            header=_header(99, p), child_frame_id=c,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=M[0, 3], y=M[1, 3], z=M[2, 3]),
                rotation=_ros_pose(M).orientation))  # type: ignore[attr-defined]
        for p, c, M in trs])
    assert ours == bytes(TS.serialize_cdr(ref, sch.TF_MESSAGE))
    for got, (p, c, M) in zip(dec.tf_message(ours), trs, strict=True):
        assert (got.parent, got.child) == (p, c)
        np.testing.assert_allclose(got.T, M, atol=1e-12)

    ours = _joined(enc.pose_stamped(5, "abc", Ms[0]))
    ref = T[sch.POSE_STAMPED](header=_header(5, "abc"), pose=_ros_pose(Ms[0]))
    assert ours == bytes(TS.serialize_cdr(ref, sch.POSE_STAMPED))
    np.testing.assert_allclose(dec.pose_stamped(ours)[2], Ms[0], atol=1e-12)

    ours = _joined(enc.pose_array(5, "base_link", Ms))
    ref = T[sch.POSE_ARRAY](header=_header(5, "base_link"), poses=[_ros_pose(M) for M in Ms])
    assert ours == bytes(TS.serialize_cdr(ref, sch.POSE_ARRAY))
    for got, M in zip(dec.pose_array(ours)[2], Ms, strict=True):
        np.testing.assert_allclose(got, M, atol=1e-12)


@pytest.mark.parametrize("n_extra", [0, 2])
def test_pointcloud2_matches_rosbags(n_extra: int) -> None:
    names = ["x", "y", "z"] + [f"f{i}" for i in range(n_extra)]
    data = np.arange(4 * len(names), dtype=np.float32).reshape(4, -1)
    ours = _joined(enc.point_cloud2(3, "base_link", names, data, True))
    fields = [T["sensor_msgs/msg/PointField"](name=nm, offset=4 * i, datatype=7, count=1)
              for i, nm in enumerate(names)]
    ref = T[sch.POINT_CLOUD2](header=_header(3, "base_link"), height=1, width=4, fields=fields,
                              is_bigendian=False, point_step=4 * len(names),
                              row_step=16 * len(names),
                              data=np.frombuffer(data.tobytes(), np.uint8), is_dense=True)
    assert ours == bytes(TS.serialize_cdr(ref, sch.POINT_CLOUD2))
    msg = dec.point_cloud2(ours)
    assert [f[0] for f in msg.fields] == names
    assert bytes(msg.data) == data.tobytes()


def test_target_observation_matches_rosbags() -> None:
    from rosbags.typesys import get_types_from_msg

    ts = get_typestore(Stores.ROS2_HUMBLE)
    ts.register(get_types_from_msg(sch.SCHEMAS[sch.TARGET_OBSERVATION].split(sch.SEP)[0],
                                   sch.TARGET_OBSERVATION))
    Tobs = ts.types[sch.TARGET_OBSERVATION]
    for valid, pos in ((True, np.array([0.5, -0.25, 2.0])), (False, None)):
        ours = _joined(enc.target_observation(11, "cam", valid, "" if valid else "why", 1.5,
                                              2.5, 40.0, pos))
        p = (0.0, 0.0, 0.0) if pos is None else pos
        ref = Tobs(header=_header(11, "cam"), valid=valid, reason="" if valid else "why",
                   u=1.5, v=2.5, area=40.0, has_position=pos is not None,
                   position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]))
        assert ours == bytes(ts.serialize_cdr(ref, sch.TARGET_OBSERVATION))
        msg = dec.target_observation(ours)
        assert (msg.valid, msg.u, msg.v, msg.area) == (valid, 1.5, 2.5, 40.0)
        assert (msg.position is None) == (pos is None)


def test_decoder_errors() -> None:
    good = _joined(enc.pose_stamped(5, "abc", np.eye(4)))
    with pytest.raises(dec.CdrError, match="cut short"):
        dec.pose_stamped(good[:-3])
    with pytest.raises(dec.CdrError, match="little-endian"):
        dec.pose_stamped(b"\x00\x00\x00\x00" + good[4:])
    with pytest.raises(dec.CdrError):
        dec.image(b"\x00\x01")


def test_bad_stamps() -> None:
    from hri_tools.logs import LogWriteError

    with pytest.raises(LogWriteError, match="outside"):
        enc.split_stamp(-1)
    with pytest.raises(LogWriteError, match="outside"):
        enc.split_stamp(2**31 * 10**9)
    assert enc.split_stamp(3_000_000_001) == (3, 1)


def test_pose_matrix_is_eq_b3_of_the_normalised_quaternion() -> None:
    """The decoder's plain-float (B.2)-(B.3) is the geometry module's, bit for bit, for
    quaternions of any accepted norm; pose7 returns that norm."""
    from hri_tools.geometry import quaternion
    from hri_tools.logs.validate import pose7

    rng = np.random.default_rng(3)
    for scale in (1e-5, 0.3, 1.0, 7.0, 1e5):
        for _ in range(200):
            values = (*rng.uniform(-3, 3, 3), *(scale * rng.normal(size=4)))
            assert pose7(values) == pytest.approx(np.linalg.norm(values[3:]), rel=1e-14)
            T = dec.pose_matrix(values)
            x, y, z, qx, qy, qz, qw = values
            R = quaternion.to_matrix(quaternion.normalize([qw, qx, qy, qz]))
            assert np.array_equal(T[:3, :3], R)
            assert T[:3, 3].tolist() == [x, y, z]
            assert T[3].tolist() == [0.0, 0.0, 0.0, 1.0]
