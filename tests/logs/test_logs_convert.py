"""hri convert on a ROS 1 bag and ROS 2 bags (sqlite3, mcap) that the test writes with rosbags."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from hri_tools.logs import ConvertError, LogReader
from hri_tools.logs.convert import convert, depth_m_to_mm, parse_maps

H, W = 6, 8
NAMES = ["j1", "j2", "j3"]


def _messages(ts, ros1: bool) -> list[tuple[str, str, int, object]]:  # type: ignore[no-untyped-def]
    """(topic, type, log time, message) of a small bag, in the typestore ``ts``."""
    T = ts.types
    out = []
    rng = np.random.default_rng(3)

    def header(t: int, frame: str) -> object:
        stamp = T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9)
        if ros1:
            return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    K = [50.0, 0, 3.5, 0, 51.0, 2.5, 0, 0, 1]
    P = [50.0, 0, 3.5, 0, 0, 51.0, 2.5, 0, 0, 0, 1, 0]
    info_kw = dict(height=H, width=W, distortion_model="plumb_bob", binning_x=0, binning_y=0,
                   roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0,
                                                             width=0, do_rectify=False))
    if ros1:
        info_kw.update(D=np.array([0.1, 0, 0, 0, 0.0]), K=np.array(K), R=np.eye(3).ravel(),
                       P=np.array(P))
    else:
        info_kw.update(d=np.array([0.1, 0, 0, 0, 0.0]), k=np.array(K), r=np.eye(3).ravel(),
                       p=np.array(P))
    out.append(("/kinect/depth/camera_info", "sensor_msgs/msg/CameraInfo", 1_000,
                T["sensor_msgs/msg/CameraInfo"](header=header(1_000, "kinect_depth"),
                                                **info_kw)))
    for k in range(4):
        t = 10**9 + k * 33_000_000
        depth = rng.uniform(0.3, 5.0, (H, W)).astype(np.float32)
        depth[0, 0], depth[0, 1], depth[0, 2] = np.nan, 0.0, 70.0  # no reading x3
        out.append(("/kinect/depth/image", "sensor_msgs/msg/Image", t + 1_000,
                    T["sensor_msgs/msg/Image"](header=header(t, "kinect_depth"), height=H,
                                               width=W, encoding="32FC1", is_bigendian=0,
                                               step=4 * W,
                                               data=np.frombuffer(depth.tobytes(), np.uint8))))
        bgr = rng.integers(0, 256, (H, W, 3)).astype(np.uint8)
        out.append(("/kinect/rgb/image", "sensor_msgs/msg/Image", t + 2_000,
                    T["sensor_msgs/msg/Image"](header=header(t, "kinect_rgb"), height=H,
                                               width=W, encoding="bgr8", is_bigendian=0,
                                               step=3 * W + 4,  # padded rows
                                               data=np.frombuffer(
                                                   np.pad(bgr.reshape(H, -1),
                                                          ((0, 0), (0, 4))).tobytes(),
                                                   np.uint8))))
        out.append(("/kinect/ir/image", "sensor_msgs/msg/Image", t + 2_500,
                    T["sensor_msgs/msg/Image"](header=header(t, "ir"), height=1, width=2,
                                               encoding="yuv422", is_bigendian=0, step=4,
                                               data=np.zeros(4, np.uint8))))
        for j in range(3):
            tj = t + j * 10_000_000
            out.append(("/joint_states", "sensor_msgs/msg/JointState", tj + 3_000,
                        T["sensor_msgs/msg/JointState"](
                            header=header(tj, ""), name=NAMES,
                            position=np.array([0.1, 0.2, 0.3]) + tj * 1e-9,
                            velocity=np.array([1.0, 2.0, 3.0]), effort=np.zeros(0))))
        tr = T["geometry_msgs/msg/TransformStamped"](
            header=header(t, "base_link"), child_frame_id="link_1",
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=1.0, y=2.0, z=3.0),
                rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=np.sin(0.25),
                                                           w=np.cos(0.25))))
        out.append(("/tf", "tf2_msgs/msg/TFMessage", t + 4_000,
                    T["tf2_msgs/msg/TFMessage"](transforms=[tr])))
        out.append(("/chatter", "std_msgs/msg/String", t + 5_000,
                    T["std_msgs/msg/String"](data="hello")))
    out.sort(key=lambda x: x[2])
    return out


def _write_ros1(path: Path) -> list:
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import get_types_from_msg

    ts = get_typestore(Stores.ROS1_NOETIC)
    if "tf2_msgs/msg/TFMessage" not in ts.types:  # not in the noetic store
        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                       "tf2_msgs/msg/TFMessage"))
    msgs = _messages(ts, ros1=True)
    with Writer(path) as w:
        conns = {}
        for topic, typ, t, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ts)
            w.write(conns[topic], t, ts.serialize_ros1(msg, typ))
    return msgs


def _write_ros2(path: Path, plugin: str) -> list:
    from rosbags.rosbag2 import StoragePlugin, Writer

    ts = get_typestore(Stores.ROS2_HUMBLE)
    msgs = _messages(ts, ros1=False)
    storage = StoragePlugin.MCAP if plugin == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=storage) as w:
        conns = {}
        for topic, typ, t, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ts)
            w.write(conns[topic], t, ts.serialize_cdr(msg, typ))
    return msgs


MAPS = ["/kinect/depth/image=/camera/depth/image_raw",
        "/kinect/depth/camera_info=/camera/depth/camera_info",
        "/kinect/rgb/image=/camera/rgb/image_raw"]


@pytest.mark.parametrize("kind", ["ros1", "ros2-sqlite3", "ros2-mcap"])
def test_convert_bag(tmp_path: Path, kind: str) -> None:
    if kind == "ros1":
        src = tmp_path / "in.bag"
        msgs = _write_ros1(src)
    else:
        src = tmp_path / "in_bag"
        msgs = _write_ros2(src, kind.split("-")[1])
    out = tmp_path / "out.mcap"
    result = convert(src, out, parse_maps(MAPS))
    assert result.skipped == {"/chatter": "type std_msgs/msg/String not converted",
                              "/kinect/ir/image": "image encoding 'yuv422' not supported"}
    assert result.topics["/camera/depth/image_raw"]["converted"] == "32FC1 m -> 16UC1 mm"
    with LogReader(out) as r:
        assert r.hri_metadata["source"] == "rosbag"
        assert set(r.topics) == {"/camera/depth/image_raw", "/camera/depth/camera_info",
                                 "/camera/rgb/image_raw", "/joint_states", "/tf"}
        cam = r.image_camera()
        assert (cam.camera.fx, cam.camera.fy, cam.camera.cx, cam.camera.cy) == (50, 51, 3.5, 2.5)
        np.testing.assert_array_equal(cam.d, [0.1, 0, 0, 0, 0])
        assert cam.frame_id == "kinect_depth"
        frames = list(r.frames())
        src_depth = [m for m in msgs if m[0] == "/kinect/depth/image"]
        assert len(frames) == len(src_depth) == 4
        for f, (_, _, t, msg) in zip(frames, src_depth, strict=True):
            m = np.frombuffer(bytes(msg.data), np.float32).reshape(H, W)
            assert f.log_time_ns == t
            assert f.stamp_ns == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            assert f.depth_mm.dtype == np.uint16
            assert list(f.depth_mm[0, :3]) == [0, 0, 0]
            np.testing.assert_array_equal(f.depth_mm[1:], np.rint(m[1:] * 1000))
            assert f.matched  # joint states at the frame stamps
            np.testing.assert_allclose(f.joints.position, np.array([0.1, 0.2, 0.3])  # type: ignore[union-attr]
                                       + f.stamp_ns * 1e-9)
        src_rgb = [m for m in msgs if m[0] == "/kinect/rgb/image"]
        for img, (_, _, _, msg) in zip(r.images("/camera/rgb/image_raw"), src_rgb, strict=True):
            assert img.encoding == "bgr8"
            padded = np.frombuffer(bytes(msg.data), np.uint8).reshape(H, -1)
            np.testing.assert_array_equal(img.array.reshape(H, -1), padded[:, :3 * W])
        (tf,) = next(r.tf())
        assert (tf.parent, tf.child) == ("base_link", "link_1")
        np.testing.assert_allclose(tf.T[:3, 3], [1, 2, 3])
        np.testing.assert_allclose(tf.T[:2, :2], [[np.cos(0.5), -np.sin(0.5)],
                                                  [np.sin(0.5), np.cos(0.5)]], atol=1e-12)
        traj = r.joint_states()
        assert traj.names == tuple(NAMES) and len(traj) == 12


def test_depth_conversion_rules() -> None:
    m = np.array([0.4004, 0.0, -1.0, np.nan, np.inf, 65.535, 65.536], np.float32)
    assert depth_m_to_mm(m).tolist() == [400, 0, 0, 0, 0, 65535, 0]


def test_bad_convert_inputs(tmp_path: Path) -> None:
    with pytest.raises(ConvertError, match="expected /OLD=/NEW"):
        parse_maps(["/a"])
    with pytest.raises(ConvertError, match="mapped twice"):
        parse_maps(["/a=/b", "/a=/c"])
    with pytest.raises(ConvertError, match="same name"):
        parse_maps(["/a=/c", "/b=/c"])
    with pytest.raises(ConvertError, match="no such bag"):
        convert(tmp_path / "missing.bag", tmp_path / "o.mcap")
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag at all")
    with pytest.raises(ConvertError, match="cannot read the bag"):
        convert(junk, tmp_path / "o.mcap")
    src = tmp_path / "in.bag"
    _write_ros1(src)
    with pytest.raises(ConvertError, match=r"topics not in in\.bag: /nope"):
        convert(src, tmp_path / "o.mcap", {"/nope": "/x"})
    assert not (tmp_path / "o.mcap").exists()


def test_convert_cli(tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    import json
    import sys

    from cli import common
    from cli.main import hri

    src = tmp_path / "in.bag"
    _write_ros1(src)
    out = tmp_path / "out.mcap"
    monkeypatch.setattr(sys, "argv", ["hri", "convert", str(src), str(out), "--json",
                                      *[a for m in MAPS for a in ("--map", m)]])
    assert common.run(hri) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["topics"]["/camera/depth/image_raw"]["count"] == 4
    assert "/chatter" in data["skipped"]
    monkeypatch.setattr(sys, "argv", ["hri", "doctor", str(out), "--json"])
    assert common.run(hri) == 1  # the bag has no camera_info for its RGB images
    report = json.loads(capsys.readouterr().out)
    failed = {c["name"]: c["detail"] for c in report["checks"] if c["status"] == "failed"}
    assert list(failed) == ["camera_info"] and "/camera/rgb/image_raw" in failed["camera_info"]


def test_ros2_directory_named_dot_bag_converts(tmp_path: Path) -> None:
    """ROS 1 or ROS 2 is decided by what the path is (a directory), never by its name."""
    from hri_tools.logs.bag_source import is_ros2_bag

    named, plain = tmp_path / "run.bag", tmp_path / "run"
    _write_ros2(named, "sqlite3")
    _write_ros2(plain, "sqlite3")
    assert is_ros2_bag(named)
    a, b = convert(named, tmp_path / "a.mcap"), convert(plain, tmp_path / "b.mcap")
    assert a.messages == b.messages > 0 and a.topics == b.topics
    ros1 = tmp_path / "x.mcap"  # a ROS 1 bag under a ROS 2 storage name
    _write_ros1(ros1)
    assert not is_ros2_bag(ros1)
    assert convert(ros1, tmp_path / "c.mcap").messages > 0


def test_readable_connections_of_a_topic_convert_when_another_does_not(tmp_path: Path
                                                                       ) -> None:
    """Two ROS 1 publishers of /joint_states, one with a definition that does not parse:
    the other's messages convert, message indices count within the topic."""
    from rosbags.rosbag1 import Writer

    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    typ = "sensor_msgs/msg/JointState"
    src = tmp_path / "two.bag"
    with Writer(src) as w:
        good = w.add_connection("/joint_states", typ, typestore=ts, callerid="/a")
        bad = w.add_connection("/joint_states", typ, msgdef="this is ::: not a msg",
                               md5sum="0" * 32, callerid="/b")
        for k in range(6):
            msg = T[typ](header=T["std_msgs/msg/Header"](
                seq=k, stamp=T["builtin_interfaces/msg/Time"](sec=1, nanosec=k), frame_id=""),
                name=["j"], position=np.array([np.nan if k == 4 else k / 3]),
                velocity=np.zeros(0), effort=np.zeros(0))
            w.write(good if k % 2 == 0 else bad, 10**9 + k, ts.serialize_ros1(msg, typ))
    result = convert(src, tmp_path / "out.mcap")
    assert result.topics["/joint_states"]["count"] == 2  # k = 0, 2 (4 is NaN)
    assert "/joint_states" in result.unreadable and "/joint_states" not in result.skipped
    assert result.rejected == {"/joint_states": 1}
    assert any(w.startswith(f"{src}: topic /joint_states: left out 1 of 3 messages")
               and "(first: message 2: position: not finite" in w for w in result.warnings)
    assert any("skipped 1 connections that cannot be read: /joint_states: type "
               f"{typ}: message definition does not parse" in w for w in result.warnings)
    with LogReader(tmp_path / "out.mcap") as r:
        assert [m.position[0] for _, m in r.decoded("/joint_states")] == [0.0, 2 / 3]


def test_hash_mismatch_is_a_warning_and_the_topic_converts(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Writer

    ts = get_typestore(Stores.ROS2_HUMBLE)
    typ = "sensor_msgs/msg/JointState"
    T = ts.types
    src = tmp_path / "in_bag"
    with Writer(src, version=9) as w:
        c = w.add_connection("/joint_states", typ,
                             msgdef=ts.generate_msgdef(typ, ros_version=2)[0],
                             rihs01="RIHS01_" + "ab" * 32)
        msg = T[typ](header=T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=1, nanosec=0), frame_id=""),
            name=["j"], position=np.array([0.5]), velocity=np.zeros(0), effort=np.zeros(0))
        w.write(c, 10**9, ts.serialize_cdr(msg, typ))
    result = convert(src, tmp_path / "out.mcap")
    assert result.topics["/joint_states"]["count"] == 1 and result.unreadable == {}
    warn = [w for w in result.warnings if "hash" in w]
    assert len(warn) == 1 and warn[0].startswith(f"{src}: topic /joint_states: type {typ}: ")
    assert f"the bag's RIHS01_{'ab' * 32}" in warn[0] and ts.hash_rihs01(typ) in warn[0]


def test_an_error_names_bag_topic_message_within_topic_and_field(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Writer

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    src = tmp_path / "in_bag"
    with Writer(src, version=9) as w:
        js = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts)
        img = w.add_connection("/cam", "sensor_msgs/msg/Image", typestore=ts)
        for k in range(3):
            head = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
                sec=1, nanosec=k), frame_id="cam")
            w.write(js, 10**9 + 2 * k, ts.serialize_cdr(T["sensor_msgs/msg/JointState"](
                header=head, name=["j"], position=np.array([0.0]), velocity=np.zeros(0),
                effort=np.zeros(0)), "sensor_msgs/msg/JointState"))
            short = k == 1  # the second image holds fewer bytes than its size says
            w.write(img, 10**9 + 2 * k + 1, ts.serialize_cdr(T["sensor_msgs/msg/Image"](
                header=head, height=2, width=2, encoding="mono8", is_bigendian=0, step=2,
                data=np.zeros(2 if short else 4, np.uint8)), "sensor_msgs/msg/Image"))
    with pytest.raises(ConvertError) as err:
        convert(src, tmp_path / "out.mcap")
    assert str(err.value).startswith(f"{src}: topic /cam: message 1 (sensor_msgs/msg/Image): "
                                     "image data (2 B) too short")
    assert not (tmp_path / "out.mcap").exists()
