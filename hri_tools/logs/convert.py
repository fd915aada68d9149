"""``hri convert``: ROS 1 ``.bag`` and ROS 2 bags (sqlite3 or mcap) into the hri log format.

Read with ``rosbags`` (``AnyReader``), written with :class:`LogWriter`.
Topics are renamed with ``OLD=NEW`` maps; log time is the bag's receive time
and header stamps are kept. Converted per type:

* ``sensor_msgs/msg/Image``: 32FC1 depth in metres becomes 16UC1 millimetres
  (rounded; NaN, ±inf, ≤ 0 and > 65.535 m become 0 = no reading); 16UC1/mono16,
  rgb8, bgr8, mono8, rgba8, bgra8 are copied; other encodings are skipped.
* ``CameraInfo`` (K, P, D and distortion model kept), ``JointState``,
  ``TFMessage`` (per-transform stamps kept), ``PoseStamped``, ``PoseArray``,
  ``PointCloud2`` with float32 x, y, z (float32 scalar fields kept).

Anything else is skipped and listed in the result, never dropped silently.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hri_tools.geometry import PinholeCamera, quaternion
from hri_tools.logs import schemas as sch
from hri_tools.logs.errors import ConvertError, LogError
from hri_tools.logs.writer import LogWriter

SUPPORTED = (sch.IMAGE, sch.CAMERA_INFO, sch.JOINT_STATE, sch.TF_MESSAGE, sch.POSE_STAMPED,
             sch.POSE_ARRAY, sch.POINT_CLOUD2)
_NUMPY = {"16UC1": "u2", "mono16": "u2", "32FC1": "f4", "rgb8": "u1", "bgr8": "u1",
          "mono8": "u1", "8UC1": "u1", "rgba8": "u1", "bgra8": "u1"}


@dataclass
class ConvertResult:
    """What was converted: per output topic its source, type, count, conversion."""

    source: str
    output: str
    messages: int = 0
    topics: dict[str, dict[str, Any]] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)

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


def _T(translation: Any, rotation: Any) -> np.ndarray:
    q = quaternion.normalize([rotation.w, rotation.x, rotation.y, rotation.z])
    T = np.eye(4)
    T[:3, :3] = quaternion.to_matrix(q)  # (B.3)
    T[:3, 3] = (translation.x, translation.y, translation.z)
    return T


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
                _T(t.transform.translation, t.transform.rotation)) for t in msg.transforms]
        stamps = [_stamp(t.header) for t in msg.transforms]
        self.w.write_tf(stamps[0] if stamps else log_time, trs, log_time_ns=log_time,
                        stamps_ns=stamps, topic=topic)
        return None

    def pose(self, topic: str, msg: Any, log_time: int) -> str | None:
        self.w.write_pose(topic, _stamp(msg.header), msg.header.frame_id,
                          _T(msg.pose.position, msg.pose.orientation), log_time)
        return None

    def pose_array(self, topic: str, msg: Any, log_time: int) -> str | None:
        self.w.write_pose_array(topic, _stamp(msg.header), msg.header.frame_id,
                                [_T(p.position, p.orientation) for p in msg.poses], log_time)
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


def convert(src: str | Path, out: str | Path, topic_map: dict[str, str] | None = None,
            progress: Callable[[int, int], None] | None = None,
            metadata: dict[str, str] | None = None) -> ConvertResult:
    """Convert the bag at ``src`` (ROS 1 ``.bag``, ROS 2 directory, ``.db3`` or ``.mcap``)."""
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    src, out = Path(src), Path(out)
    topic_map = dict(topic_map or {})
    if not src.exists():
        raise ConvertError(f"{src}: no such bag")
    result = ConvertResult(str(src), str(out))
    try:
        reader = AnyReader([src], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except (AnyReaderError, LogError) as exc:
        raise ConvertError(f"{src}: cannot read the bag: {exc}") from None
    except Exception as exc:  # rosbags raises assorted errors on a non-bag
        raise ConvertError(f"{src}: cannot read the bag ({type(exc).__name__}: {exc})"
                           ) from None
    try:
        unknown = sorted(set(topic_map) - {c.topic for c in reader.connections})
        if unknown:
            raise ConvertError(f"--map: topics not in {src.name}: {', '.join(unknown)}")
        meta = {"source": "rosbag", "converted_from": src.name,
                "topic_map": json.dumps(topic_map, sort_keys=True)}
        meta.update(metadata or {})
        w = LogWriter(out, meta)
        conv = _Converter(w, result)
        handlers = {sch.IMAGE: conv.image, sch.CAMERA_INFO: conv.camera_info,
                    sch.JOINT_STATE: conv.joint_state, sch.TF_MESSAGE: conv.tf,
                    sch.POSE_STAMPED: conv.pose, sch.POSE_ARRAY: conv.pose_array,
                    sch.POINT_CLOUD2: conv.cloud}
        conns = []
        for c in reader.connections:
            if c.msgtype in handlers:
                conns.append(c)
            else:
                result.skipped[c.topic] = f"type {c.msgtype} not converted"
        total = sum(c.msgcount for c in conns)
        try:
            for k, (conn, log_time, raw) in enumerate(reader.messages(connections=conns)):
                topic = topic_map.get(conn.topic, conn.topic)
                if conn.topic in result.skipped:
                    continue
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except Exception as exc:
                    raise ConvertError(f"{src}: topic {conn.topic}: message does not "
                                       f"decode ({exc})") from None
                try:
                    note = handlers[conn.msgtype](topic, msg, int(log_time))
                except _Skip as skip:
                    result.skipped[conn.topic] = str(skip)
                    continue
                entry = result.topics.setdefault(topic, {"from": conn.topic,
                                                         "type": conn.msgtype, "count": 0})
                if note:
                    entry["converted"] = note
                entry["count"] += 1
                result.messages += 1
                if progress is not None:
                    progress(k + 1, total)
        except BaseException:
            w.close(status="failed")
            w.partial.unlink(missing_ok=True)
            raise
        w.close()
    finally:
        reader.close()
    return result
