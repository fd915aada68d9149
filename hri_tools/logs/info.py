"""What ``hri info`` shows: duration, topics, types, counts, rates, sizes, encodings,
camera models and joint names of a log, read from its summary and indexes."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from hri_tools.logs import mcap_read as mr
from hri_tools.logs import schemas as sch
from hri_tools.logs.errors import LogError
from hri_tools.logs.reader import LogReader


@dataclass
class TopicSummary:
    """One topic: type, count, log-time span, mean rate, bytes, and image details."""

    topic: str
    type: str
    count: int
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
    """A CameraInfo topic's pinhole model (first message)."""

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
    metadata: dict[str, dict[str, str]]
    topics: list[TopicSummary] = field(default_factory=list)
    cameras: list[CameraSummary] = field(default_factory=list)
    joint_names: list[str] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


def log_info(path: str | Path) -> LogInfo:
    """Summarise the log at ``path`` (decodes only the first message of image, camera_info
    and joint-state topics)."""
    with LogReader(path) as r:
        idx = r.index
        with open(r.path, "rb") as f:
            times = mr.read_message_indexes(f, idx)
        info = LogInfo(
            path=str(r.path), file_size=idx.size, profile=r.profile, library=r.library,
            start_ns=r.start_ns, end_ns=r.end_ns, duration_s=r.duration_s,
            message_count=r.message_count, chunk_count=len(idx.chunk_indexes),
            compression=sorted({c.compression or "none" for c in idx.chunk_indexes}),
            metadata=r.metadata)
        for name in sorted(r.topics):
            t = r.topics[name]
            entries = times.get(t.channel_id, [])
            first = min((e[0] for e in entries), default=None)
            last = max((e[0] for e in entries), default=None)
            rate = None
            if first is not None and last is not None and last > first and len(entries) > 1:
                rate = (len(entries) - 1) / ((last - first) / 1e9)
            ts = TopicSummary(name, t.type, t.count, first, last, rate,
                              sum(e[1] for e in entries))
            if t.type == sch.IMAGE and t.count:
                _, msg = next(r.decoded(name))
                ts.encoding, ts.frame_id = msg.encoding, msg.frame_id
                ts.width, ts.height = msg.width, msg.height
            elif t.type == sch.CAMERA_INFO and t.count:
                cam = r.camera_info(name)
                c = cam.camera
                info.cameras.append(CameraSummary(name, cam.frame_id, c.width, c.height, c.fx,
                                                  c.fy, c.cx, c.cy, cam.distortion_model,
                                                  [float(x) for x in cam.d]))
                ts.frame_id = cam.frame_id
            elif t.type == sch.JOINT_STATE and t.count and info.joint_names is None:
                _, msg = next(r.decoded(name))
                info.joint_names = list(msg.names)
                ts.frame_id = msg.frame_id
            info.topics.append(ts)
        if info.message_count == 0:
            raise LogError(f"{r.path}: the log is empty (no messages)")
    return info
