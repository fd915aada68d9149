"""What ``hri info`` shows: duration, topics (with their channel counts), types, counts,
rates, sizes, encodings, camera models and joint names of a log.

Counts and log-time spans come from the message indexes of an indexed log, from
the linear scan otherwise (:mod:`layout`), or, on an indexed log whose chunks lack
message indexes, from reading the messages: they always equal what the ``mcap``
stream reader counts."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hri_tools.logs import mcap_read as mr
from hri_tools.logs import schemas as sch
from hri_tools.logs.errors import LogError, LogTopicError
from hri_tools.logs.images import camera_model
from hri_tools.logs.reader import LogReader


@dataclass
class TopicSummary:
    """One topic: type, count, log-time span, mean rate, bytes, and image details."""

    topic: str
    type: str
    count: int
    channels: int
    first_ns: int | None
    last_ns: int | None
    rate_hz: float | None
    bytes: int
    encoding: str | None = None
    frame_id: str | None = None
    width: int | None = None
    height: int | None = None


@dataclass
class CameraSummary:
    """A CameraInfo topic's camera (first message): size (px) and K (px) of its images'
    pixels (binning and ROI applied; as logged when they cannot be), the distortion
    model and D as logged, binning (x, y) and ROI (px of the full sensor, as logged).
    ``readable`` False, with the one-line reason in ``refused``, for a camera the tools
    do not read images with (e.g. a fisheye, ``equidistant`` with D ≠ 0)."""

    topic: str
    frame_id: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion_model: str
    distortion: list[float]
    readable: bool = True
    refused: str = ""
    binning: list[int] = field(default_factory=lambda: [1, 1])
    roi: dict[str, int | bool] = field(default_factory=dict)


@dataclass
class LogInfo:
    """Everything ``hri info`` reports about a log."""

    path: str
    file_size: int
    profile: str
    library: str
    start_ns: int
    end_ns: int
    duration_s: float
    message_count: int
    chunk_count: int
    compression: list[str]
    layout: str
    metadata: dict[str, dict[str, str]]
    topics: list[TopicSummary] = field(default_factory=list)
    cameras: list[CameraSummary] = field(default_factory=list)
    joint_names: list[str] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict. No JSON inside strings: a metadata value that is a JSON
        object or array (``task``, ``obstacles``, ``versions`` ...) is moved, decoded,
        from ``metadata`` to ``metadata_decoded`` (same record and key); every other
        value stays in ``metadata`` as the text it is."""
        out = asdict(self)
        raw, decoded = split_json_metadata(self.metadata)
        out["metadata"] = raw
        out["metadata_decoded"] = decoded
        return out


def split_json_metadata(metadata: dict[str, dict[str, str]]
                        ) -> tuple[dict[str, dict[str, str]], dict[str, dict[str, Any]]]:
    """``metadata`` (record → key → text) split into the plain texts and the values
    that are JSON objects or arrays, decoded (a record appears in the second only if
    it has one). A text that merely parses as a JSON scalar (``"0"``, ``"true"``)
    stays a text: only the writer knows whether it meant a number."""
    raw: dict[str, dict[str, str]] = {}
    decoded: dict[str, dict[str, Any]] = {}
    for name, data in metadata.items():
        raw[name] = {}
        for key, text in data.items():
            value = _json_container(text)
            if value is None:
                raw[name][key] = text
            else:
                decoded.setdefault(name, {})[key] = value
    return raw, decoded


def _json_container(text: str) -> dict[str, Any] | list[Any] | None:
    """``text`` decoded when it is a JSON object or array, else None."""
    import json

    if not text.lstrip().startswith(("{", "[")):
        return None
    try:
        value = json.loads(text)
    except ValueError:
        return None
    return value if isinstance(value, (dict, list)) else None


def topic_times(r: LogReader) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per topic (all its channels), the sorted log times (ns) of its messages and their
    data sizes (bytes; from the message indexes when the log has them,
    :func:`~hri_tools.logs.mcap_read.message_index_times`)."""
    per: dict[int, tuple[np.ndarray, np.ndarray]] | None = None
    if r.linear is not None:
        lin = r.linear
        per = {}
        for c in np.unique(lin.channel):
            m = lin.channel == c
            per[int(c)] = (lin.log_time[m], lin.size[m])
    else:
        with open(r.path, "rb") as f:
            per = mr.message_index_times(f, r.index)
    if per is None:  # chunks without message indexes: read the messages
        acc: dict[int, tuple[list[int], list[int]]] = {}
        for _, m in r.messages():
            a = acc.setdefault(m.channel_id, ([], []))
            a[0].append(m.log_time)
            a[1].append(len(m.data))
        per = {c: (np.array(t, np.int64), np.array(z, np.int64)) for c, (t, z) in acc.items()}
    out = {}
    for name, t in r.topics.items():
        parts = [per[c] for c in t.channel_ids if c in per]
        times = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0, np.int64)
        sizes = np.concatenate([p[1] for p in parts]) if parts else np.zeros(0, np.int64)
        order = np.argsort(times, kind="stable")
        out[name] = (times[order], sizes[order])
    return out


def camera_summary(r: LogReader, topic: str) -> CameraSummary:
    """The first CameraInfo of ``topic`` described, whether or not the tools can read
    images with it (info describes any log): K alone (``CameraModel.pinhole``), and
    what :func:`~hri_tools.logs.images.camera_model` refuses in ``refused``."""
    _, msg = next(r.decoded(topic))
    d = [float(x) for x in msg.d]
    binning, roi = [max(msg.binning_x, 1), max(msg.binning_y, 1)], msg.roi._asdict()
    try:
        cam = camera_model(msg, topic)
    except LogTopicError as exc:  # K as logged
        K = msg.K
        return CameraSummary(topic, msg.frame_id, msg.width, msg.height, float(K[0, 0]),
                             float(K[1, 1]), float(K[0, 2]), float(K[1, 2]),
                             msg.distortion_model, d, readable=False, refused=str(exc),
                             binning=binning, roi=roi)
    c = cam.pinhole
    return CameraSummary(topic, msg.frame_id, c.width, c.height, c.fx, c.fy, c.cx, c.cy,
                         msg.distortion_model, d, readable=cam.lens is not None,
                         refused=cam.refused, binning=binning, roi=roi)


def log_info(path: str | Path) -> LogInfo:
    """Summarise the log at ``path`` (decodes only the first message of image, camera_info
    and joint-state topics)."""
    with LogReader(path) as r:
        idx = r.index
        times = topic_times(r)
        if r.linear is not None:
            chunks, compression = r.linear.chunks, sorted(r.linear.compression)
        else:
            chunks = len(idx.chunk_indexes)
            compression = sorted({c.compression or "none" for c in idx.chunk_indexes})
        info = LogInfo(
            path=str(r.path), file_size=idx.size, profile=r.profile, library=r.library,
            start_ns=r.start_ns, end_ns=r.end_ns, duration_s=r.duration_s,
            message_count=r.message_count, chunk_count=chunks, compression=compression,
            layout="indexed" if idx.indexed else f"linear scan ({idx.reason})",
            metadata=r.metadata)
        for name in sorted(r.topics):
            t = r.topics[name]
            stamps, sizes = times[name]
            first = int(stamps[0]) if len(stamps) else None
            last = int(stamps[-1]) if len(stamps) else None
            rate = None
            if first is not None and last is not None and last > first and len(stamps) > 1:
                rate = (len(stamps) - 1) / ((last - first) / 1e9)
            ts = TopicSummary(name, t.type, len(stamps), len(t.channel_ids), first, last, rate,
                              int(sizes.sum()))
            if t.conflict:  # the channels disagree: nothing more to decode
                info.topics.append(ts)
                continue
            if t.type == sch.IMAGE and t.count:
                _, msg = next(r.decoded(name))
                ts.encoding, ts.frame_id = msg.encoding, msg.frame_id
                ts.width, ts.height = msg.width, msg.height
            elif t.type == sch.CAMERA_INFO and t.count:
                info.cameras.append(camera_summary(r, name))
                ts.frame_id = info.cameras[-1].frame_id
            elif t.type == sch.JOINT_STATE and t.count and info.joint_names is None:
                _, msg = next(r.decoded(name))
                info.joint_names = list(msg.names)
                ts.frame_id = msg.frame_id
            info.topics.append(ts)
        if info.message_count == 0:
            raise LogError(f"{r.path}: the log is empty (no messages)")
    return info
