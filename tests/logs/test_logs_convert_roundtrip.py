"""hri convert round trips through rosbags' writers and back, and the bags it must refuse.

Bags are written here with rosbags' ROS 1 writer and its ROS 2 writer (sqlite3 and
mcap storage); the converted log is read back with rosbags (its raw ``.mcap``
storage reader and the ROS 2 Humble typestore); then with our reader and
``hri doctor``, which must accept every log convert writes.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from hri_tools.logs import ConvertError, LogReader
from hri_tools.logs.convert import convert
from hri_tools.logs.doctor import doctor
from hri_tools.logs.validate import MAX_TRANSLATION_ABS

# Not unit, w < 0, digits that no decimal round trip keeps: copied, never normalised.
QUATS = [(0.1, -0.2, 0.3, -0.9), (1 / 3, 2 / 7, -5 / 11, np.nextafter(0.5, 1.0)),
         (0.0, 0.0, 0.0, -1.0)]
# |t| up to the readers' cap (MAX_TRANSLATION_ABS, 1e4 m) itself.
TRANS = [(1 / 3, -2.5e-7, 1e4 / 7), (np.pi, -np.e, -MAX_TRANSLATION_ABS), (-0.0, 5e-324, 1.0)]
# What real bags hold and no reader of a log accepts: (translation, quaternion, field).
BAD = [((np.nan, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), "translation"),  # a tracker lost its target
       ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), "rotation"),  # a default-initialised pose
       ((np.nextafter(MAX_TRANSLATION_ABS, np.inf), 0.0, 0.0), (0.0, 0.0, 0.0, 1.0),
        "translation"),
       ((0.0, 0.0, 0.0), (np.inf, 0.0, 0.0, 1.0), "rotation")]
TF_TYPES = {"ros1": ["tf/msg/tfMessage", "tf2_msgs/msg/TFMessage"],
            "ros2": ["tf2_msgs/msg/TFMessage"]}


def _store(ros1: bool):  # type: ignore[no-untyped-def]
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if ros1:  # neither TF type is in rosbags' noetic store
        for name in TF_TYPES["ros1"]:
            ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", name))
    return ts


def _messages(ts, ros1: bool, bad: bool = False) -> list[tuple[str, str, int, object]]:  # type: ignore[no-untyped-def]
    """Three messages per topic; with ``bad``, then each of BAD on /pose, and one /tf (/tf2)
    and one /poses message holding a good and a BAD[0] pose."""
    T = ts.types

    def header(t: int, frame: str) -> object:
        stamp = T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9)
        kw = {"seq": 7} if ros1 else {}
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame, **kw)

    def quat(q: tuple) -> object:
        return T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])

    def pose(p: tuple, q: tuple) -> object:
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]), orientation=quat(q))

    def tf(t: int, pqs: list) -> list:
        return [T["geometry_msgs/msg/TransformStamped"](
            header=header(t + i, "base_link"), child_frame_id=f"link_{i}",
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=p[0], y=p[1], z=p[2]),
                rotation=quat(q))) for i, (p, q) in enumerate(pqs)]

    out = []
    tf_types = TF_TYPES["ros1" if ros1 else "ros2"]
    good = list(zip(TRANS, QUATS, strict=True))
    mixed = [good[0], BAD[0][:2]]
    for k in range(4 if bad else 3):
        t = 10**9 + k * 10**8
        pqs = good if k < 3 else mixed
        for j, typ in enumerate(tf_types):  # ROS 1: /tf as tf/tfMessage, /tf2 as tf2_msgs
            out.append(("/tf" if j == 0 else "/tf2", typ, t + 10 + j,
                        T[typ](transforms=tf(t, pqs))))
        for p, q in (good[k:k + 1] if k < 3 else [b[:2] for b in BAD]):
            out.append(("/pose", "geometry_msgs/msg/PoseStamped", t + 20,
                        T["geometry_msgs/msg/PoseStamped"](header=header(t, "world"),
                                                           pose=pose(p, q))))
        out.append(("/poses", "geometry_msgs/msg/PoseArray", t + 30,
                    T["geometry_msgs/msg/PoseArray"](header=header(t, "world"),
                                                     poses=[pose(p, q) for p, q in pqs])))
    return out


def _write(path: Path, kind: str, extra=None, bad: bool = False) -> tuple[list, list[bytes]]:  # type: ignore[no-untyped-def]
    """Write a bag of ``kind`` (ros1, ros2-sqlite3, ros2-mcap); returns messages and raw bytes."""
    ros1 = kind == "ros1"
    ts = _store(ros1)
    msgs = _messages(ts, ros1, bad)
    raws = []
    if ros1:
        from rosbags.rosbag1 import Writer as Writer1

        writer = Writer1(path)
    else:
        from rosbags.rosbag2 import StoragePlugin
        from rosbags.rosbag2 import Writer as Writer2

        plugin = StoragePlugin.MCAP if kind.endswith("mcap") else StoragePlugin.SQLITE3
        writer = Writer2(path, version=9, storage_plugin=plugin)
    with writer as w:
        conns = {}
        if extra is not None:
            extra(w, ts)
        for topic, typ, t, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ts)
            raw = bytes(ts.serialize_ros1(msg, typ) if ros1 else ts.serialize_cdr(msg, typ))
            raws.append(raw)
            w.write(conns[topic], t, raw)
    return msgs, raws


def _read_back(path: Path) -> list[tuple[str, str, int, bytes, object]]:
    """(topic, type, log time, CDR bytes, message) of an MCAP file, read by rosbags."""
    from rosbags.rosbag2 import Reader

    ts = get_typestore(Stores.ROS2_HUMBLE)
    out = []
    with Reader(path) as r:
        for conn, t, raw in r.messages():
            out.append((conn.topic, conn.msgtype, t, bytes(raw),
                        ts.deserialize_cdr(raw, conn.msgtype)))
    return out


def _bits(values: list[float]) -> bytes:
    return np.asarray(values, dtype=np.float64).tobytes()


def _pose_bits(p: object, q: object) -> bytes:
    return _bits([p.x, p.y, p.z, q.x, q.y, q.z, q.w])  # type: ignore[attr-defined]


def _check_with_hri(path: Path) -> int:
    """``hri doctor`` passes ``path`` and LogReader decodes every message; returns the count."""
    report = doctor(path)
    assert not report.failed, [c for c in report.checks if c.status == "failed"]
    n = 0
    with LogReader(path) as r:
        for topic in r.topics:
            n += sum(1 for _ in r.decoded(topic))
    return n


@pytest.mark.parametrize("kind", ["ros1", "ros2-sqlite3", "ros2-mcap"])
def test_poses_and_quaternions_pass_bit_for_bit(tmp_path: Path, kind: str) -> None:
    src = tmp_path / ("in.bag" if kind == "ros1" else "in_bag")
    msgs, raws = _write(src, kind, bad=True)
    out = tmp_path / "out.mcap"
    result = convert(src, out)
    assert result.skipped == {} and result.unreadable == {}
    # the out-of-range messages are left out, counted per topic and reported
    tf_topics = ["/tf", "/tf2"] if kind == "ros1" else ["/tf"]
    assert result.rejected == {"/pose": len(BAD), "/poses": 1} | {t: 1 for t in tf_topics}
    warn = {w.split(": topic ")[1].split(":")[0]: w for w in result.warnings
            if ": topic " in w}
    assert set(warn) == set(result.rejected)
    assert all(w.startswith(f"{src}: topic ") for w in warn.values())
    assert f"left out {len(BAD)} of {3 + len(BAD)} messages" in warn["/pose"]
    assert "(first: message 3: pose: translation: not finite" in warn["/pose"]
    assert "(first: message 3: base_link->link_1: translation: not finite" in warn["/tf"]
    assert "(first: message 3: pose 1: translation: not finite" in warn["/poses"]
    skipped = len(result.rejected) + len(BAD) - 1
    msgs, raws = msgs[:-skipped], raws[:-skipped]  # the bad ones come last
    assert all(m[2] < 10**9 + 3 * 10**8 for m in msgs)
    assert result.messages == len(msgs) == _check_with_hri(out)
    if kind == "ros1":
        assert result.topics["/tf"]["type"] == "tf/msg/tfMessage"
        assert result.topics["/tf2"]["type"] == "tf2_msgs/msg/TFMessage"
    back = _read_back(out)
    assert [(b[0], b[2]) for b in back] == [(m[0], m[2]) for m in msgs]
    for (topic, _, _, src_msg), (_, typ, _, raw, msg), src_raw in zip(msgs, back, raws,
                                                                       strict=True):
        if topic.startswith("/tf"):
            assert typ == "tf2_msgs/msg/TFMessage"
            pairs = list(zip(src_msg.transforms, msg.transforms, strict=True))
            assert all(a.child_frame_id == b.child_frame_id for a, b in pairs)
            assert [(a.header.stamp.sec, a.header.stamp.nanosec) for a, _ in pairs] == \
                [(b.header.stamp.sec, b.header.stamp.nanosec) for _, b in pairs]
            got = [_pose_bits(b.transform.translation, b.transform.rotation) for _, b in pairs]
            want = [_pose_bits(a.transform.translation, a.transform.rotation) for a, _ in pairs]
        elif topic == "/pose":
            got = [_pose_bits(msg.pose.position, msg.pose.orientation)]
            want = [_pose_bits(src_msg.pose.position, src_msg.pose.orientation)]
        else:
            got = [_pose_bits(p.position, p.orientation) for p in msg.poses]
            want = [_pose_bits(p.position, p.orientation) for p in src_msg.poses]
        assert got == want, topic
        if kind != "ros1":  # the same CDR encoding: the message is copied byte for byte
            assert raw == src_raw, topic
    # and back: the converted log converts again to the same messages
    again = tmp_path / "again.mcap"
    convert(out, again)
    assert [b[:4] for b in _read_back(again)] == [b[:4] for b in back]


def _service_events(w, ts) -> None:  # type: ignore[no-untyped-def]
    """Service-event connections as rosbag2 writes them: definitions that do not parse."""
    c = w.add_connection("/add_two_ints/_service_event", "example_interfaces/srv/AddTwoInts_Event",
                         msgdef="int64 a\nint64 b\n---\nint64 sum\n",
                         rihs01="RIHS01_" + "0" * 64)
    w.add_connection("/set/_service_event", "example_interfaces/srv/SetBool_Event",
                     msgdef="service_msgs/ServiceEventInfo info\n"
                            "example_interfaces/srv/SetBool_Request[<=1] request\n",
                     rihs01="RIHS01_" + "1" * 64)
    w.write(c, 5, b"\x00\x01\x00\x00" + bytes(16))


@pytest.mark.parametrize("plugin", ["sqlite3", "mcap"])
def test_unparseable_connections_are_skipped_and_listed(tmp_path: Path, plugin: str,
                                                        monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    from rosbags.highlevel import AnyReader

    src = tmp_path / "in_bag"
    msgs, _ = _write(src, f"ros2-{plugin}", extra=_service_events)
    with pytest.raises(Exception, match="Could not parse"), AnyReader([src]):
        pass  # what aborted hri convert before
    out = tmp_path / "out.mcap"
    result = convert(src, out)
    assert set(result.unreadable) == {"/add_two_ints/_service_event", "/set/_service_event"}
    assert all("message definition does not parse" in r and "\n" not in r
               for r in result.unreadable.values())
    assert set(result.unreadable) <= set(result.skipped)
    assert result.messages == len(msgs)  # the rest converts
    assert len(result.warnings) == 2 and "skipped 2 connections" in result.warnings[0]
    from cli import common
    from cli.main import hri

    monkeypatch.setattr(sys, "argv", ["hri", "convert", str(src), str(tmp_path / "o2.mcap"),
                                      "--json"])
    assert common.run(hri) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert set(data["unreadable"]) == set(result.unreadable)
    lines = captured.err.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("hri: warning: skipped 2 connections")


def _chatter_only(path: Path) -> None:
    from rosbags.rosbag1 import Writer

    ts = get_typestore(Stores.ROS1_NOETIC)
    with Writer(path) as w:
        c = w.add_connection("/chatter", "std_msgs/msg/String", typestore=ts)
        w.add_connection("/empty", "sensor_msgs/msg/JointState", typestore=ts)
        for k in range(3):
            w.write(c, 10 + k, ts.serialize_ros1(ts.types["std_msgs/msg/String"](data="x"),
                                                 "std_msgs/msg/String"))


def test_nothing_converts_is_an_error(tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    from cli import common
    from cli.main import hri

    src = tmp_path / "chatter.bag"
    _chatter_only(src)
    out = tmp_path / "out.mcap"
    with pytest.raises(ConvertError, match=r"nothing to convert; topics found: /chatter "
                       r"\(std_msgs/msg/String\), /empty \(sensor_msgs/msg/JointState\); "
                       r"an hri log needs at least one of sensor_msgs/msg/Image"):
        convert(src, out)
    assert list(tmp_path.iterdir()) == [src]  # no output, no .partial
    monkeypatch.setattr(sys, "argv", ["hri", "convert", str(src), str(out)])
    assert common.run(hri) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hri: error: ") and "/chatter" in err[0]
    assert not out.exists()


def _zstd_mcap(path: Path) -> None:
    """A ROS 2 MCAP storage file from the official writer, zstd chunks, with /tf."""
    from mcap.writer import CompressionType, Writer

    ts = get_typestore(Stores.ROS2_HUMBLE)
    msgs = _messages(ts, ros1=False)
    with path.open("wb") as f:
        w = Writer(f, chunk_size=256, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="test")
        ids: dict[str, int] = {}
        for topic, typ, t, msg in msgs:
            if topic not in ids:
                sid = w.register_schema(typ, "ros2msg", ts.generate_msgdef(typ, ros_version=2)[0]
                                        .encode())
                ids[topic] = w.register_channel(topic, "cdr", sid)
            w.add_message(ids[topic], t, bytes(ts.serialize_cdr(msg, typ)), t)
        w.finish()


def test_corrupt_chunk_is_one_line(tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    from mcap.reader import make_reader

    src = tmp_path / "in.mcap"
    _zstd_mcap(src)
    assert convert(src, tmp_path / "ok.mcap").messages == 9
    with src.open("rb") as f:
        chunks = list(make_reader(f).get_summary().chunk_indexes)  # type: ignore[union-attr]
    data = bytearray(src.read_bytes())
    for ci in chunks[1:]:  # the first chunk holds schemas and channels: keep it readable
        mid = ci.chunk_start_offset + ci.chunk_length - ci.compressed_size // 2
        data[mid:mid + 8] = b"\xff" * 8
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(ConvertError, match=r"bad\.mcap: cannot read the bag") as err:
        convert(bad, tmp_path / "o.mcap")
    assert "\n" not in str(err.value)
    assert not (tmp_path / "o.mcap").exists()
    from cli import common
    from cli.main import hri

    monkeypatch.setattr(sys, "argv", ["hri", "convert", str(bad), str(tmp_path / "o.mcap")])
    assert common.run(hri) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in lines[0]


def test_output_never_the_input(tmp_path: Path) -> None:
    from hri_tools.atomic import OutputError

    src = tmp_path / "in.mcap"
    _zstd_mcap(src)
    before = src.read_bytes()
    with pytest.raises(OutputError, match="is the input"):
        convert(src, src)
    assert src.read_bytes() == before


def test_ros1_topic_on_two_connections_converts_whole(tmp_path: Path) -> None:
    """Two publishers of one topic (two ROS 1 connections): every message, in time order."""
    from rosbags.rosbag1 import Writer as Writer1

    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    typ = "sensor_msgs/msg/JointState"
    src = tmp_path / "two.bag"
    with Writer1(src) as w:
        conns = [w.add_connection("/joint_states", typ, typestore=ts, callerid=f"/node_{i}")
                 for i in range(2)]
        for k in range(10):
            stamp = T["builtin_interfaces/msg/Time"](sec=1, nanosec=k * 1000)
            msg = T[typ](header=T["std_msgs/msg/Header"](seq=k, stamp=stamp, frame_id=""),
                         name=["j"], position=np.array([k / 3]), velocity=np.zeros(0),
                         effort=np.zeros(0))
            w.write(conns[k % 2], 10**9 + k * 1000, ts.serialize_ros1(msg, typ))
    out = tmp_path / "out.mcap"
    assert convert(src, out).topics["/joint_states"]["count"] == 10
    back = _read_back(out)
    assert [b[2] for b in back] == [10**9 + k * 1000 for k in range(10)]
    assert [b[4].position[0] for b in back] == [k / 3 for k in range(10)]


def test_default_initialised_pose_converts_with_a_warning_and_passes_doctor(
        tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    """A ROS 2 bag with a default-initialised PoseStamped (zero quaternion): exit 0, one
    warning line naming bag, topic, message and field; the log passes ``hri doctor``."""
    from rosbags.rosbag2 import Writer

    from cli import common
    from cli.main import hri

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    typ = "geometry_msgs/msg/PoseStamped"
    src = tmp_path / "in_bag"
    with Writer(src, version=9) as w:
        c = w.add_connection("/pose", typ, typestore=ts)
        for k, qw in enumerate((1.0, 0.0, 1.0)):  # message 1: every field left at 0
            msg = T[typ](header=T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=1, nanosec=k), frame_id="world"),
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=qw)))
            w.write(c, 10**9 + k, ts.serialize_cdr(msg, typ))
    out = tmp_path / "out.mcap"
    monkeypatch.setattr(sys, "argv", ["hri", "convert", str(src), str(out), "--json"])
    assert common.run(hri) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["rejected"] == {"/pose": 1} and data["topics"]["/pose"]["count"] == 2
    assert f"hri: warning: {src}: topic /pose: left out 1 of 3 messages with values no " \
        "reader accepts (first: message 1: pose: rotation: zero quaternion)" in captured.err
    monkeypatch.setattr(sys, "argv", ["hri", "doctor", str(out)])
    assert common.run(hri) == 0
    assert _check_with_hri(out) == 2
