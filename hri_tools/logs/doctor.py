"""``hri doctor``: structural checks of a log, each passed / warned / failed.

One linear pass over the data section (:mod:`scan`) decodes every chunk
(CRC checked) and every message, checking its values with the same functions
as every reader (:mod:`validate`); the summary is checked against what the pass
found, and the log is opened with :class:`LogReader` as every other command opens
it. A log without a summary or without statistics is valid (it is read by a
linear scan). Checks: summary, readable, data section complete, chunk CRCs,
message counts, encodings (cdr, not the ros1 profile), decoding, values,
monotonic stamps per topic, expected image encodings, camera_info present for
each image topic, label images aligned with depth, joint names consistent, joint
states covering the depth frames, metadata. Every channel of a topic counts as
that topic.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from mcap.records import Channel, Metadata, Schema

from hri_tools.logs import cdr_decode as dec
from hri_tools.logs import mcap_read as mr
from hri_tools.logs import schemas as sch
from hri_tools.logs.doctor_checks import (
    FAILED,
    PASSED,
    WARNED,
    content_checks,
    metadata_check,
    ranges,
)
from hri_tools.logs.errors import DoctorFailedError, DoctorValueError, LogError
from hri_tools.logs.interpolate import DEFAULT_TOLERANCE_NS
from hri_tools.logs.layout import Layout, read_layout
from hri_tools.logs.reader import DECODERS, LogReader, decode_checked, normalize_type
from hri_tools.logs.scan import ChunkEvent, ScanEnd, scan
from hri_tools.logs.validate import BadValueError

#: checks whose failure means the log holds values the other commands refuse (exit 2)
VALUE_CHECKS = ("values", "joint values (URDF)")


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

    def failure(self) -> DoctorValueError | DoctorFailedError | None:
        """The error ``hri doctor`` ends with: None if nothing failed;
        :class:`DoctorValueError` (exit 2) when a value check failed, the log holding
        values every other command refuses as bad input; else
        :class:`DoctorFailedError` (exit 1: damage, missing structure)."""
        failed = [c for c in self.checks if c.status == FAILED]
        if not failed:
            return None
        names = ", ".join(c.name for c in failed)
        msg = f"{self.path}: {len(failed)} checks failed ({names})"
        values = next((c for c in failed if c.name in VALUE_CHECKS), None)
        if values is not None:
            return DoctorValueError(f"{msg}; {values.name}: {values.detail}")
        return DoctorFailedError(msg)

    def add(self, name: str, status: str, detail: str) -> None:
        """Append a check."""
        self.checks.append(Check(name, status, detail))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        d = asdict(self)
        d["failed"] = self.failed
        return d


@dataclass
class TopicFindings:
    """What the pass found on one topic (every channel of it)."""

    topic: str
    type: str
    message_encoding: str
    channels: set[int] = field(default_factory=set)
    kinds: set[tuple[str, str]] = field(default_factory=set)
    count: int = 0
    stamps: list[tuple[int, int]] = field(default_factory=list)  # (log time, stamp)
    log_backwards: int = 0
    last_log: int = -1
    decode_errors: int = 0
    first_error: str = ""
    value_errors: int = 0
    first_value_error: str = ""
    encodings: set[str] = field(default_factory=set)
    sizes: set[tuple[int, int]] = field(default_factory=set)
    names: set[tuple[str, ...]] = field(default_factory=set)
    q_min: dict[str, float] = field(default_factory=dict)  # per joint name, rad or m
    q_max: dict[str, float] = field(default_factory=dict)

    def sorted_stamps(self) -> list[int]:
        """Header stamps in log-time order (every channel merged)."""
        return [s for _, s in sorted(self.stamps, key=lambda p: p[0])]


def _summary_check(report: DoctorReport, path: Path) -> Layout | None:
    try:
        with open(path, "rb") as f:
            layout = read_layout(f, path)
    except LogError as exc:
        report.add("summary", FAILED, str(exc).split(": ", 1)[-1])
        return None
    st = layout.statistics
    profile = layout.header.profile
    if layout.statistics_disagree:
        report.add("summary", WARNED, f"{layout.statistics_disagree} (the statistics "
                   f"disagree with the indexes: read by a linear scan), profile {profile!r}")
    elif layout.indexed:
        report.add("summary", PASSED, f"{len(layout.chunk_indexes)} chunks, "
                   f"{st.message_count if st else '?'} messages, profile {profile!r}")
    else:
        report.add("summary", PASSED, f"{layout.reason} (valid: read by a linear scan), "
                   f"profile {profile!r}")
    return layout


def doctor(path: str | Path, progress: Callable[[int, int], None] | None = None,
           tolerance_ns: int = DEFAULT_TOLERANCE_NS, *, model: Any = None) -> DoctorReport:
    """Run every check on the log at ``path`` (not MCAP at all: :class:`LogFormatError`);
    ``model``: the robot the log is of (a :class:`~hri_tools.robot.RobotModel`, its joint
    names and limits checked; None: the bundled DIA10 stand-in)."""
    path = Path(path)
    report = DoctorReport(str(path))
    if not path.is_file():
        raise LogError(f"{path}: no such log file")
    with open(path, "rb") as f:
        mr.check_magic(f, path)  # not MCAP at all: nothing to check
    layout = _summary_check(report, path)
    if layout is not None:
        try:
            with LogReader(path):
                pass
            report.add("readable", PASSED, "opens as every hri command opens it")
        except LogError as exc:
            report.add("readable", FAILED, str(exc).split(": ", 1)[-1])

    by_topic: dict[str, TopicFindings] = {}
    of_channel: dict[int, TopicFindings] = {}
    schemas: dict[int, Schema] = dict(layout.schemas) if layout else {}
    metadata: list[Metadata] = []
    chunks_ok, bad = 0, []
    end: ScanEnd | None = None
    orphans = 0
    names_cache: dict = {}

    def on_channel(ch: Channel) -> None:
        if ch.id in of_channel:
            return
        sc = schemas.get(ch.schema_id)
        type_name = normalize_type(sc.name) if sc else ""
        t = by_topic.setdefault(ch.topic, TopicFindings(ch.topic, type_name, ch.message_encoding))
        t.channels.add(ch.id)
        t.kinds.add((type_name, ch.message_encoding))
        of_channel[ch.id] = t

    def on_message(m: mr.RawMessage) -> None:
        nonlocal orphans
        t = of_channel.get(m.channel_id)
        if t is None:
            orphans += 1
            return
        t.count += 1
        if m.log_time < t.last_log:
            t.log_backwards += 1
        t.last_log = m.log_time
        if t.type not in DECODERS or t.message_encoding != sch.MESSAGE_ENCODING or \
                len(t.kinds) > 1:
            return
        try:
            kw = {"names_cache": names_cache} if t.type == sch.JOINT_STATE else {}
            msg = decode_checked(t.type, t.topic, m.data, **kw)
        except BadValueError as exc:
            t.value_errors += 1
            t.first_value_error = t.first_value_error or f"{exc} at log time {m.log_time} ns"
            return
        except dec.CdrError as exc:
            t.decode_errors += 1
            t.first_error = t.first_error or str(exc)
            return
        if t.type == sch.TF_MESSAGE:
            return
        stamp = msg[0] if isinstance(msg, tuple) else msg.stamp_ns
        t.stamps.append((m.log_time, stamp))
        if t.type == sch.IMAGE:
            t.encodings.add(msg.encoding)
            t.sizes.add((msg.width, msg.height))
        elif t.type == sch.CAMERA_INFO:
            t.sizes.add((msg.width, msg.height))
        elif t.type == sch.JOINT_STATE:
            t.names.add(msg.names)
            for name, v in zip(msg.names, msg.position, strict=False):
                v = float(v)
                if v < t.q_min.get(name, math.inf):
                    t.q_min[name] = v
                if v > t.q_max.get(name, -math.inf):
                    t.q_max[name] = v

    if layout is not None:
        for ch in layout.channels.values():
            on_channel(ch)
    for event in scan(path, progress):
        if isinstance(event, Schema):
            schemas.setdefault(event.id, event)
        elif isinstance(event, Channel):
            on_channel(event)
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
    _structure_checks(report, layout, end, chunks_ok, bad, by_topic, orphans)
    _encoding_checks(report, layout, by_topic)
    content_checks(report, by_topic, tolerance_ns, model=model)
    metadata_check(report, metadata)
    return report


def _structure_checks(report: DoctorReport, layout: Layout | None, end: ScanEnd,
                      chunks_ok: int, bad: list[ChunkEvent], by_topic: dict[str, TopicFindings],
                      orphans: int) -> None:
    if end.complete:
        report.add("data section", PASSED, "complete (DataEnd reached)")
    else:
        extra = f"; at least {end.lost_at_least} messages in the cut chunk" \
            if end.lost_at_least else ""
        report.add("data section", FAILED, end.reason + extra)
    if bad:
        items = [f"offset {b.offset}: {b.error}" for b in bad]
        report.add("chunk CRCs", FAILED, f"{len(bad)} of {chunks_ok + len(bad)} chunks "
                   f"unreadable: {ranges(items, 2)}")
    else:
        report.add("chunk CRCs", PASSED, f"{chunks_ok} chunks decompress, CRCs match")
    total = sum(t.count for t in by_topic.values())
    if total == 0:
        report.add("messages", FAILED, "the log has no readable messages")
    elif orphans:
        report.add("messages", FAILED, f"{orphans} messages on channels never defined")
    else:
        report.add("messages", PASSED, f"{total} messages on {len(by_topic)} topics")
    if layout is not None and layout.statistics is not None:
        stats = layout.statistics.channel_message_counts
        wrong = [f"{t.topic}: summary {sum(stats.get(c, 0) for c in t.channels)}, found "
                 f"{t.count}" for t in by_topic.values()
                 if sum(stats.get(c, 0) for c in t.channels) != t.count]
        if wrong and layout.statistics_disagree:  # known at open: read by a linear scan
            report.add("message counts", WARNED, "statistics wrong, every command counts "
                       f"the data instead: {ranges(wrong)}")
        elif wrong:
            report.add("message counts", FAILED, ranges(wrong))
        else:
            report.add("message counts", PASSED, "summary statistics match the data")
    else:
        report.add("message counts", PASSED, "no Statistics record (valid; counted by the "
                   "scan)")


def _encoding_checks(report: DoctorReport, layout: Layout | None,
                     by_topic: dict[str, TopicFindings]) -> None:
    """The topics hri decodes must be CDR (ros2 profile); one type per topic."""
    profile = layout.header.profile if layout is not None else ""
    wrong = [f"{t.topic} ({t.message_encoding})" for t in by_topic.values()
             if t.type in DECODERS and t.message_encoding != sch.MESSAGE_ENCODING]
    mixed = [f"{t.topic} ({len(t.channels)} channels: {sorted(t.kinds)})"
             for t in by_topic.values() if len(t.kinds) > 1]
    if profile == "ros1" or wrong:
        report.add("message encoding", FAILED, f"profile {profile!r}; hri reads cdr (ros2) "
                   "messages" + (": " + ranges(wrong) if wrong else "")
                   + "; convert the bag with `hri convert`")
    elif mixed:
        report.add("message encoding", FAILED, "channels of one topic differ in type or "
                   "encoding: " + ranges(mixed))
    else:
        if profile != sch.PROFILE:
            report.add("profile", WARNED, f"profile {profile!r}, expected 'ros2'")
        report.add("message encoding", PASSED, "every topic hri reads is cdr, one type per "
                   "topic")
