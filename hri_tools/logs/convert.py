"""``hri convert``: ROS 1 ``.bag`` and ROS 2 bags (sqlite3 or mcap) into the hri log format.

Read with ``rosbags``' ROS 1 and ROS 2 readers one connection at a time
(:mod:`hri_tools.logs.bag_source`), written with :class:`LogWriter`.
Topics are renamed with ``OLD=NEW`` maps; log time is the bag's receive time
and header stamps are kept. Converted per type:

* ``sensor_msgs/msg/Image``: 32FC1 depth in metres becomes 16UC1 millimetres
  (rounded; NaN, ±inf, ≤ 0 and > 65.535 m become 0 = no reading); 16UC1/mono16,
  rgb8, bgr8, mono8, rgba8, bgra8 are copied; other encodings are skipped.
* ``CameraInfo`` (K, P, D and distortion model kept), ``JointState``,
  ``TFMessage`` (``tf2_msgs``, and ROS 1 ``tf/tfMessage``; per-transform stamps
  kept), ``PoseStamped``, ``PoseArray``, ``PointCloud2`` with float32 x, y, z
  (float32 scalar fields kept).

Poses and quaternions are copied as they are (the seven float64 values, bit for
bit: no renormalising, no sign change). A message holding a value that every
reader of the log would refuse (:mod:`hri_tools.logs.validate`: a NaN pose from a
tracker that lost its target, a zero quaternion of a default-initialised pose, a
translation beyond 10 km, non-finite joint positions) is left out and counted per
topic in ``rejected``, with one warning per topic naming the bag, the topic, the
first such message (its index within the topic) and the field: the log written
always passes ``hri doctor``. Anything else is skipped and listed in the result,
never dropped silently; so are connections whose message definition does not
parse (e.g. rosbag2 service-event topics), and the rest converts (other
connections of the same topic included). A bag of which nothing converts is an
error (:class:`ConvertError`) naming the topics it holds and the types that
convert. Any other failure is one line naming the bag, the topic, the message's
index within the topic and what is wrong.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hri_tools.atomic import check_output
from hri_tools.geometry import PinholeCamera
from hri_tools.logs import schemas as sch
from hri_tools.logs.bag_source import BagSource, one_line, open_bag
from hri_tools.logs.errors import ConvertError, LogError
from hri_tools.logs.writer import LogWriter
from hri_tools.logs.writer_checks import WriteValueError

#: ROS 1 ``tf/tfMessage`` (rosbags' name for it): the same layout as ``tf2_msgs``.
ROS1_TF_MESSAGE = "tf/msg/tfMessage"
SUPPORTED = (sch.IMAGE, sch.CAMERA_INFO, sch.JOINT_STATE, sch.TF_MESSAGE, ROS1_TF_MESSAGE,
             sch.POSE_STAMPED, sch.POSE_ARRAY, sch.POINT_CLOUD2)
_DEPTH_ENCODINGS = ("16UC1", "32FC1", "mono16")
_NUMPY = {"16UC1": "u2", "mono16": "u2", "32FC1": "f4", "rgb8": "u1", "bgr8": "u1",
          "mono8": "u1", "8UC1": "u1", "rgba8": "u1", "bgra8": "u1"}


@dataclass
class ConvertResult:
    """What was converted: per output topic its source, type, count, conversion.

    ``skipped``: source topic -> why it was not converted (type, encoding, ...);
    ``unreadable``: source topic -> why (some of) its connections could not be read
    (in ``skipped`` too when none of them could); ``rejected``: source topic -> how
    many of its messages were left out for a value the readers refuse;
    ``warnings``: one line each, for the user.
    """

    source: str
    output: str
    messages: int = 0
    topics: dict[str, dict[str, Any]] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    unreadable: dict[str, str] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


def parse_maps(items: Sequence[str]) -> dict[str, str]:
    """``["/old=/new", ...]`` -> {old: new}; a malformed item raises :class:`ConvertError`."""
    out: dict[str, str] = {}
    for item in items:
        old, sep, new = item.partition("=")
        old, new = old.strip(), new.strip()
        if not sep or not old.startswith("/") or not new.startswith("/"):
            raise ConvertError(f"--map {item!r}: expected /OLD=/NEW")
        if old in out:
            raise ConvertError(f"--map: topic {old} mapped twice")
        out[old] = new
    if len(set(out.values())) != len(out):
        raise ConvertError("--map: two topics mapped to the same name")
    return out


def _stamp(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _pose(translation: Any, rotation: Any) -> np.ndarray:
    """(x, y, z, qx, qy, qz, qw) exactly as in the message (the writer copies them)."""
    return np.array([translation.x, translation.y, translation.z,
                     rotation.x, rotation.y, rotation.z, rotation.w], dtype=np.float64)


def depth_m_to_mm(depth_m: np.ndarray) -> np.ndarray:
    """32FC1 metres -> uint16 millimetres, 0 where there is no valid reading."""
    mm = np.rint(np.asarray(depth_m, dtype=np.float64) * 1000.0)
    bad = ~np.isfinite(mm) | (mm <= 0) | (mm > 65535)
    return np.where(bad, 0, mm).astype(np.uint16)


def _image_array(msg: Any, topic: str) -> np.ndarray:
    dt = np.dtype(_NUMPY[msg.encoding]).newbyteorder(">" if msg.is_bigendian else "<")
    channels = sch.IMAGE_ENCODINGS[msg.encoding][1]
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    raw = np.asarray(msg.data, dtype=np.uint8)
    if raw.size < h * step or step < w * channels * dt.itemsize:
        raise ConvertError(f"{topic}: image data ({raw.size} B) too short for {h}x{w} "
                           f"{msg.encoding} step {step}")
    rows = raw[:h * step].reshape(h, step)[:, :w * channels * dt.itemsize]
    a = np.ascontiguousarray(rows).view(dt).astype(dt.newbyteorder("<"))
    return a.reshape((h, w) if channels == 1 else (h, w, channels))


class _Skip(Exception):  # noqa: N818 - control flow, never leaves this module
    """This topic cannot be converted (the reason is the message)."""


class _Converter:
    def __init__(self, w: LogWriter, result: ConvertResult) -> None:
        self.w = w
        self.result = result
        self.encodings: dict[str, str] = {}  # output topic -> image encoding written

    def image(self, topic: str, msg: Any, log_time: int) -> str | None:
        enc = msg.encoding
        if enc not in _NUMPY:
            raise _Skip(f"image encoding {enc!r} not supported")
        a = _image_array(msg, topic)
        note = None
        if enc == "32FC1":
            a, enc, note = depth_m_to_mm(a), "16UC1", "32FC1 m -> 16UC1 mm"
        elif enc == "8UC1":
            enc = "mono8"
        self.w.write_image(topic, _stamp(msg.header), msg.header.frame_id, a, enc, log_time)
        self.encodings[topic] = enc
        return note

    def camera_info(self, topic: str, msg: Any, log_time: int) -> str | None:
        K = np.asarray(getattr(msg, "k", None) if hasattr(msg, "k") else msg.K,
                       dtype=float).reshape(3, 3)
        P = np.asarray(msg.p if hasattr(msg, "p") else msg.P, dtype=float).reshape(3, 4)
        d = np.asarray(msg.d if hasattr(msg, "d") else msg.D, dtype=float)
        if K[0, 0] <= 0 or K[1, 1] <= 0 or msg.width == 0 or msg.height == 0:
            raise _Skip("camera_info without intrinsics")
        cam = PinholeCamera(int(msg.width), int(msg.height), K[0, 0], K[1, 1], K[0, 2],
                            K[1, 2])
        self.w.write_camera_info(_stamp(msg.header), cam, msg.header.frame_id, topic, log_time,
                                 distortion=d, distortion_model=msg.distortion_model or
                                 "plumb_bob", P=P)
        return None

    def joint_state(self, topic: str, msg: Any, log_time: int) -> str | None:
        n = len(msg.name)
        vel = np.asarray(msg.velocity, dtype=float)
        eff = np.asarray(msg.effort, dtype=float)
        self.w.write_joint_state(_stamp(msg.header), list(msg.name), msg.position,
                                 vel if vel.size == n else None, log_time,
                                 effort=eff if eff.size == n else None, topic=topic)
        return None

    def tf(self, topic: str, msg: Any, log_time: int) -> str | None:
        trs = [(t.header.frame_id, t.child_frame_id,
                _pose(t.transform.translation, t.transform.rotation)) for t in msg.transforms]
        stamps = [_stamp(t.header) for t in msg.transforms]
        self.w.write_tf(stamps[0] if stamps else log_time, trs, log_time_ns=log_time,
                        stamps_ns=stamps, topic=topic)
        return None

    def pose(self, topic: str, msg: Any, log_time: int) -> str | None:
        self.w.write_pose(topic, _stamp(msg.header), msg.header.frame_id,
                          _pose(msg.pose.position, msg.pose.orientation), log_time)
        return None

    def pose_array(self, topic: str, msg: Any, log_time: int) -> str | None:
        self.w.write_pose_array(topic, _stamp(msg.header), msg.header.frame_id,
                                [_pose(p.position, p.orientation) for p in msg.poses], log_time)
        return None

    def cloud(self, topic: str, msg: Any, log_time: int) -> str | None:
        fields = {f.name: f for f in msg.fields}
        if not {"x", "y", "z"} <= fields.keys() or msg.is_bigendian:
            raise _Skip("point cloud without little-endian x, y, z")
        n, step = int(msg.width) * int(msg.height), int(msg.point_step)
        raw = np.asarray(msg.data, dtype=np.uint8)[:n * step]
        cols = {}
        for name, f in fields.items():
            if f.datatype != 7 or f.count != 1:
                if name in "xyz":
                    raise _Skip(f"point field {name!r} is not float32")
                continue
            cols[name] = np.ndarray((n,), "<f4", raw.tobytes(), int(f.offset), (step,))
        pts = np.stack([cols.pop("x"), cols.pop("y"), cols.pop("z")], axis=1)
        self.w.write_pointcloud(topic, _stamp(msg.header), msg.header.frame_id, pts, log_time,
                                fields=cols)
        return None


def _nothing_error(src: Path, bag: BagSource) -> ConvertError:
    found = ", ".join(f"{c.topic} ({c.msgtype})" for c in
                      sorted({c.topic: c for c in bag.reader.connections}.values(),
                             key=lambda c: c.topic)) or "none"
    return ConvertError(f"{src}: nothing to convert; topics found: {found}; an hri log needs "
                        f"at least one of {', '.join(SUPPORTED)} (a depth image, 16UC1 or "
                        f"32FC1, with its camera_info, for filter and replay)")


def _run(bag: BagSource, w: LogWriter, result: ConvertResult, topic_map: dict[str, str],
         progress: Callable[[int, int], None] | None) -> None:
    conv = _Converter(w, result)
    handlers = {sch.IMAGE: conv.image, sch.CAMERA_INFO: conv.camera_info,
                sch.JOINT_STATE: conv.joint_state, sch.TF_MESSAGE: conv.tf,
                ROS1_TF_MESSAGE: conv.tf, sch.POSE_STAMPED: conv.pose,
                sch.POSE_ARRAY: conv.pose_array, sch.POINT_CLOUD2: conv.cloud}
    conns = []
    for c in bag.connections:
        if c.msgtype in handlers:
            conns.append(c)
        else:
            result.skipped[c.topic] = f"type {c.msgtype} not converted"
    total = sum(c.msgcount for c in conns)
    index: dict[str, int] = {}  # source topic -> index of the next message within it
    first_bad: dict[str, str] = {}  # source topic -> its first rejected message and field
    dropped: set[str] = set()  # topics a handler found unconvertible
    for k, (conn, log_time, raw) in enumerate(bag.messages(conns)):
        if progress is not None and k:
            progress(k, total)
        i = index.get(conn.topic, 0)
        index[conn.topic] = i + 1
        if conn.topic in dropped:
            continue
        at = f"{bag.path}: topic {conn.topic}: message {i}"
        topic = topic_map.get(conn.topic, conn.topic)
        try:
            msg = bag.deserialize(raw, conn.msgtype)
        except Exception as exc:
            raise ConvertError(f"{at} does not decode as {conn.msgtype} "
                               f"({one_line(exc)})") from None
        try:
            note = handlers[conn.msgtype](topic, msg, log_time)
        except _Skip as skip:
            result.skipped[conn.topic] = str(skip)
            dropped.add(conn.topic)
            continue
        except WriteValueError as bad:
            result.rejected[conn.topic] = result.rejected.get(conn.topic, 0) + 1
            first_bad.setdefault(conn.topic, f"message {i}: {_field(bad, topic)}")
            continue
        except LogError as exc:
            raise ConvertError(f"{at} ({conn.msgtype}): {_after_topic(str(exc), topic)}"
                               ) from None
        except Exception as exc:  # a field missing or of the wrong kind in the bag
            raise ConvertError(f"{at} ({conn.msgtype}) cannot be converted "
                               f"({one_line(exc)})") from None
        entry = result.topics.setdefault(topic, {"from": conn.topic, "type": conn.msgtype,
                                                 "count": 0})
        if note:
            entry["converted"] = note
        if topic in conv.encodings:
            entry["encoding"] = conv.encodings[topic]
        entry["count"] += 1
        result.messages += 1
    if progress is not None:
        progress(sum(index.values()), total)
    for src_topic, n in sorted(result.rejected.items()):
        result.warnings.append(
            f"{bag.path}: topic {src_topic}: left out {n} of {index[src_topic]} messages "
            f"with values no reader accepts (first: {first_bad[src_topic]})")


def _after_topic(text: str, topic: str) -> str:
    """A writer error without its leading ``topic: `` (the caller names the topic)."""
    return text[len(topic) + 2:] if text.startswith(f"{topic}: ") else text


def _field(bad: WriteValueError, topic: str) -> str:
    """Where in the message a rejected value is: pose or transform, field, what is wrong."""
    where = _after_topic(bad.name, topic)
    where = "" if where == topic else f"{where}: "
    return f"{where}{bad.field}: {bad.detail}"


def convert(src: str | Path, out: str | Path, topic_map: dict[str, str] | None = None,
            progress: Callable[[int, int], None] | None = None,
            metadata: dict[str, str] | None = None) -> ConvertResult:
    """Convert the bag at ``src`` (ROS 1 ``.bag``, ROS 2 directory, ``.db3`` or ``.mcap``).

    Raises :class:`ConvertError` (one line) on an unreadable or damaged bag, a bad
    ``topic_map`` or a bag of which nothing converts; ``out`` is then not written.
    """
    src, out = Path(src), Path(out)
    topic_map = dict(topic_map or {})
    if not src.exists():
        raise ConvertError(f"{src}: no such bag")
    check_output(out, inputs=[src], force=True)  # never the input (overwriting: the CLI's call)
    result = ConvertResult(str(src), str(out))
    bag = open_bag(src)
    try:
        unknown = sorted(set(topic_map) - {c.topic for c in bag.reader.connections})
        if unknown:
            raise ConvertError(f"--map: topics not in {src.name}: {', '.join(unknown)}")
        result.unreadable = dict(bag.unreadable)
        result.skipped.update({t: r for t, r in bag.unreadable.items()
                               if t in bag.unreadable_topics})
        if bag.unreadable:
            result.warnings.append(
                f"skipped {bag.unreadable_connections} connections that cannot be read: "
                + "; ".join(f"{t}: {r}" for t, r in sorted(bag.unreadable.items())))
        result.warnings.extend(f"{src}: {w}" for w in bag.warnings)
        meta = {"source": "rosbag", "converted_from": src.name,
                "topic_map": json.dumps(topic_map, sort_keys=True)}
        meta.update(metadata or {})
        w = LogWriter(out, meta)
        try:
            _run(bag, w, result, topic_map, progress)
            if result.messages == 0:
                raise _nothing_error(src, bag)
        except BaseException:
            w.close(status="failed")
            w.partial.unlink(missing_ok=True)
            raise
        w.close()
    finally:
        bag.close()
    if not any(e["type"] == sch.IMAGE and e.get("encoding") in _DEPTH_ENCODINGS
               for e in result.topics.values()):
        result.warnings.append("no depth image (16UC1 or 32FC1) converted: hri filter and "
                               "hri replay need one")
    return result
