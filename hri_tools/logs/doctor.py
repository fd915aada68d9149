"""``hri doctor``: structural checks of a log, each passed / warned / failed.

One linear pass over the data section (:mod:`scan`) decodes every chunk
(CRC checked) and every message; the summary is checked against what the
pass found. Checks: summary readable, data section complete, chunk CRCs,
message counts, schemas and decoding, monotonic stamps per topic, expected
image encodings, camera_info present for each image topic, label images
aligned with depth, joint names consistent, joint states covering the depth
frames, metadata.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Metadata, Schema

from hri_tools.logs import cdr_decode as dec
from hri_tools.logs import mcap_read as mr
from hri_tools.logs import schemas as sch
from hri_tools.logs.errors import LogError
from hri_tools.logs.images import DEPTH_ENCODINGS
from hri_tools.logs.interpolate import DEFAULT_TOLERANCE_NS, JointTrajectory
from hri_tools.logs.reader import DECODERS, normalize_type
from hri_tools.logs.scan import ChunkEvent, ScanEnd, scan

PASSED, WARNED, FAILED = "passed", "warned", "failed"
EXPECTED_ENCODINGS = {sch.DEPTH_TOPIC: DEPTH_ENCODINGS, sch.GT_LABELS_TOPIC: ("16UC1",),
                      sch.RGB_TOPIC: ("rgb8", "bgr8")}
#: image topics that have no camera_info of their own (aligned with the depth image)
NO_CAMERA_INFO = (sch.GT_LABELS_TOPIC,)


@dataclass
class Check:
    """One check's outcome."""

    name: str
    status: str
    detail: str


@dataclass
class DoctorReport:
    """All checks of one log, and the recovery result if one was asked for."""

    path: str
    checks: list[Check] = field(default_factory=list)
    recovery: dict[str, Any] | None = None

    @property
    def failed(self) -> bool:
        """True if any check failed."""
        return any(c.status == FAILED for c in self.checks)

    def add(self, name: str, status: str, detail: str) -> None:
        """Append a check."""
        self.checks.append(Check(name, status, detail))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        d = asdict(self)
        d["failed"] = self.failed
        return d


@dataclass
class _Topic:
    channel: Channel
    type: str
    count: int = 0
    stamps: list[int] = field(default_factory=list)
    log_backwards: int = 0
    last_log: int = -1
    decode_errors: int = 0
    first_error: str = ""
    encodings: set[str] = field(default_factory=set)
    sizes: set[tuple[int, int]] = field(default_factory=set)
    names: set[tuple[str, ...]] = field(default_factory=set)


def _ranges(items: list[str], limit: int = 4) -> str:
    return ", ".join(items[:limit]) + (f" (+{len(items) - limit} more)" if len(items) > limit
                                        else "")


def doctor(path: str | Path, progress: Callable[[int, int], None] | None = None,
           tolerance_ns: int = DEFAULT_TOLERANCE_NS) -> DoctorReport:
    """Run every check on the log at ``path`` (not MCAP at all: :class:`LogFormatError`)."""
    path = Path(path)
    report = DoctorReport(str(path))
    index: mr.McapIndex | None = None
    if not path.is_file():
        raise LogError(f"{path}: no such log file")
    with open(path, "rb") as f:
        mr.check_magic(f, path)  # not MCAP at all: nothing to check
    try:
        with open(path, "rb") as f:
            index = mr.read_index(f, path)
        profile = index.header.profile
        report.add("summary", PASSED, f"{len(index.chunk_indexes)} chunks, "
                   f"{index.statistics.message_count if index.statistics else '?'} messages, "
                   f"profile {profile!r}")
        if profile != sch.PROFILE:
            report.add("profile", WARNED, f"profile {profile!r}, expected 'ros2'")
    except LogError as exc:
        report.add("summary", FAILED, str(exc).split(": ", 1)[-1])

    topics: dict[int, _Topic] = {}
    schemas: dict[int, Schema] = dict(index.schemas) if index else {}
    metadata: list[Metadata] = []
    chunks_ok, bad = 0, []
    end: ScanEnd | None = None
    orphans = 0
    names_cache: dict = {}

    def on_message(m: mr.RawMessage) -> None:
        nonlocal orphans
        t = topics.get(m.channel_id)
        if t is None:
            orphans += 1
            return
        t.count += 1
        if m.log_time < t.last_log:
            t.log_backwards += 1
        t.last_log = m.log_time
        fn = DECODERS.get(t.type)
        if fn is None or t.channel.message_encoding != sch.MESSAGE_ENCODING:
            return
        try:
            msg = fn(m.data, names_cache=names_cache) if t.type == sch.JOINT_STATE \
                else fn(m.data)
        except dec.CdrError as exc:
            t.decode_errors += 1
            t.first_error = t.first_error or str(exc)
            return
        if t.type == sch.TF_MESSAGE:
            return
        stamp = msg[0] if isinstance(msg, tuple) else msg.stamp_ns
        t.stamps.append(stamp)
        if t.type == sch.IMAGE:
            t.encodings.add(msg.encoding)
            t.sizes.add((msg.width, msg.height))
        elif t.type == sch.CAMERA_INFO:
            t.sizes.add((msg.width, msg.height))
        elif t.type == sch.JOINT_STATE:
            t.names.add(msg.names)

    for event in scan(path, progress):
        if isinstance(event, Schema):
            schemas.setdefault(event.id, event)
        elif isinstance(event, Channel):
            sc = schemas.get(event.schema_id)
            topics.setdefault(event.id, _Topic(event, normalize_type(sc.name) if sc else ""))
        elif isinstance(event, Metadata):
            metadata.append(event)
        elif isinstance(event, ChunkEvent):
            if event.ok:
                chunks_ok += 1
                for m in event.messages:
                    on_message(m)
            else:
                bad.append(event)
        elif isinstance(event, mr.RawMessage):
            on_message(event)
        elif isinstance(event, ScanEnd):
            end = event
    assert end is not None
    _structure_checks(report, index, end, chunks_ok, bad, topics, orphans)
    _content_checks(report, topics, tolerance_ns)
    _metadata_check(report, metadata)
    return report


def _structure_checks(report: DoctorReport, index: mr.McapIndex | None, end: ScanEnd,
                      chunks_ok: int, bad: list[ChunkEvent], topics: dict[int, _Topic],
                      orphans: int) -> None:
    if end.complete:
        report.add("data section", PASSED, "complete (DataEnd and summary follow)")
    else:
        extra = f"; at least {end.lost_at_least} messages in the cut chunk" \
            if end.lost_at_least else ""
        report.add("data section", FAILED, end.reason + extra)
    if bad:
        items = [f"offset {b.offset}: {b.error}" for b in bad]
        report.add("chunk CRCs", FAILED, f"{len(bad)} of {chunks_ok + len(bad)} chunks "
                   f"unreadable: {_ranges(items, 2)}")
    else:
        report.add("chunk CRCs", PASSED, f"{chunks_ok} chunks decompress, CRCs match")
    total = sum(t.count for t in topics.values())
    if total == 0:
        report.add("messages", FAILED, "the log has no readable messages")
    elif orphans:
        report.add("messages", FAILED, f"{orphans} messages on channels never defined")
    else:
        report.add("messages", PASSED, f"{total} messages on {len(topics)} topics")
    if index is not None and index.statistics is not None:
        stats = index.statistics.channel_message_counts
        wrong = [f"{t.channel.topic}: summary {stats.get(cid, 0)}, found {t.count}"
                 for cid, t in topics.items() if stats.get(cid, 0) != t.count]
        if wrong:
            report.add("message counts", FAILED, _ranges(wrong))
        else:
            report.add("message counts", PASSED, "summary statistics match the data")


def _content_checks(report: DoctorReport, topics: dict[int, _Topic], tolerance_ns: int
                    ) -> None:
    by_topic = {t.channel.topic: t for t in topics.values()}
    unknown = [f"{t.channel.topic} ({t.type or 'no schema'})" for t in by_topic.values()
               if t.type not in DECODERS or t.channel.message_encoding != "cdr"]
    errors = [f"{t.channel.topic}: {t.decode_errors} ({t.first_error})"
              for t in by_topic.values() if t.decode_errors]
    if errors:
        report.add("decoding", FAILED, "messages that do not decode: " + _ranges(errors))
    elif unknown:
        report.add("decoding", WARNED, "topics of types hri does not decode: " + _ranges(unknown))
    else:
        report.add("decoding", PASSED, "every message decodes as its schema")

    backwards = []
    for t in by_topic.values():
        n = int(np.sum(np.diff(np.asarray(t.stamps, dtype=np.int64)) < 0)) if t.stamps else 0
        if n:
            backwards.append(f"{t.channel.topic} ({n}x)")
    if backwards:
        report.add("monotonic stamps", FAILED, "header stamps go backwards on "
                   + _ranges(backwards))
    else:
        late = [t.channel.topic for t in by_topic.values() if t.log_backwards]
        if late:
            report.add("monotonic stamps", WARNED, "stamps monotonic; log times out of order "
                       "on " + _ranges(late))
        else:
            report.add("monotonic stamps", PASSED, "header stamps never go backwards")

    images = {n: t for n, t in by_topic.items() if t.type == sch.IMAGE}
    bad_enc = []
    for name, t in images.items():
        allowed = EXPECTED_ENCODINGS.get(name)
        for enc in sorted(t.encodings):
            if enc not in sch.IMAGE_ENCODINGS:
                bad_enc.append(f"{name}: unknown encoding {enc!r}")
            elif allowed is not None and enc not in allowed:
                bad_enc.append(f"{name}: {enc!r}, expected {'/'.join(allowed)}")
    if bad_enc:
        report.add("encodings", FAILED, _ranges(bad_enc))
    elif images:
        report.add("encodings", PASSED, ", ".join(f"{n} {'/'.join(sorted(t.encodings))}"
                                                  for n, t in sorted(images.items())))
    missing, size_mismatch = [], []
    for name, t in images.items():
        if name in NO_CAMERA_INFO:
            continue
        info = by_topic.get(sch.camera_info_topic(name))
        if info is None or info.type != sch.CAMERA_INFO or info.count == 0:
            missing.append(f"{name} (no {sch.camera_info_topic(name)})")
        elif t.sizes and info.sizes and t.sizes != info.sizes:
            size_mismatch.append(f"{name} {sorted(t.sizes)} vs camera_info {sorted(info.sizes)}")
    if missing:
        report.add("camera_info", FAILED, "image topics without camera_info: "
                   + _ranges(missing))
    elif size_mismatch:
        report.add("camera_info", FAILED, "image size differs from camera_info: "
                   + _ranges(size_mismatch))
    elif images:
        report.add("camera_info", PASSED, "every image topic has a matching camera_info")
    labels, depth = by_topic.get(sch.GT_LABELS_TOPIC), by_topic.get(sch.DEPTH_TOPIC)
    if labels is not None and depth is not None:
        if labels.sizes != depth.sizes:
            report.add("labels aligned", FAILED, f"label size {sorted(labels.sizes)} differs "
                       f"from depth {sorted(depth.sizes)}")
        elif not set(labels.stamps) <= set(depth.stamps):
            report.add("labels aligned", WARNED, "some label images have no depth frame of "
                       "the same stamp")
        else:
            report.add("labels aligned", PASSED, "label images match depth size and stamps")
    _joint_checks(report, by_topic, tolerance_ns)


def _joint_checks(report: DoctorReport, by_topic: dict[str, _Topic], tolerance_ns: int
                  ) -> None:
    js = [t for t in by_topic.values() if t.type == sch.JOINT_STATE]
    for t in js:
        name = t.channel.topic
        dup = [n for n in t.names if len(set(n)) != len(n)]
        if len(t.names) > 1 or dup:
            report.add(f"joint names {name}", FAILED, f"{len(t.names)} different name lists"
                       + (" (duplicate names)" if dup else ""))
            continue
        names = next(iter(t.names), ())
        try:
            from hri_tools.robot import joint_names

            urdf = list(joint_names())
        except Exception:  # the robot model is optional for the check
            urdf = []
        if urdf and list(names) != urdf:
            report.add(f"joint names {name}", WARNED, f"{len(names)} joints, consistent, but "
                       f"not the {len(urdf)} joints of the DIA10 stand-in in URDF order")
        else:
            report.add(f"joint names {name}", PASSED, f"{len(names)} joints, same in every "
                       "message")
    depth = by_topic.get(sch.DEPTH_TOPIC)
    joints = by_topic.get(sch.JOINT_STATES_TOPIC)
    if depth is None or not depth.stamps:
        return
    if joints is None or not joints.stamps:
        report.add("joint coverage", WARNED, "no joint states: depth frames cannot be matched")
        return
    s = np.sort(np.asarray(joints.stamps, dtype=np.int64))
    traj = JointTrajectory(sch.JOINT_STATES_TOPIC, (), s, np.zeros((len(s), 0)), None)
    _, ok = traj.at_many(np.asarray(depth.stamps, dtype=np.int64), tolerance_ns)
    n_bad = int(np.sum(~ok))
    tol = f"{tolerance_ns / 1e6:g} ms"
    if n_bad:
        report.add("joint coverage", WARNED, f"{n_bad} of {len(ok)} depth frames have no joint "
                   f"state within {tol} on both sides (reported unmatched)")
    else:
        report.add("joint coverage", PASSED, f"every depth frame has joint states within {tol}")


def _metadata_check(report: DoctorReport, metadata: list[Metadata]) -> None:
    meta: dict[str, dict[str, str]] = {}
    for m in metadata:
        meta.setdefault(m.name, {}).update(m.metadata)
    hri = meta.get(sch.METADATA_NAME)
    status = meta.get(sch.STATUS_METADATA_NAME, {}).get("status")
    if hri is None or "format_version" not in hri:
        report.add("metadata", WARNED, "no 'hri' metadata record with format_version")
    elif status not in (None, "complete"):
        report.add("metadata", WARNED, f"recording status {status!r}")
    else:
        report.add("metadata", PASSED, f"format_version {hri['format_version']}, "
                   f"source {hri.get('source', '?')}")
