"""Depth frames, each with the joint state interpolated to its stamp, in one pass.

The depth topic and the joint-state topic are read together in log-time
order; a frame waits until a joint sample stamped at or after it has been read
(joint stamps are checked never to go backwards), so the match is the same as
with the whole trajectory in hand (:mod:`interpolate`). If frames pile up (a
log whose joint states were logged far behind the images), the joint states
are loaded in a separate pass instead.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from hri_tools.logs import schemas as sch
from hri_tools.logs.cdr_decode import CdrError
from hri_tools.logs.chunk_scan import chunk_groups
from hri_tools.logs.errors import LogValueError
from hri_tools.logs.images import depth_array
from hri_tools.logs.interpolate import (
    DEFAULT_TOLERANCE_NS,
    JointMatch,
    JointStream,
)
from hri_tools.logs.joint_block import decode_block, decode_rows
from hri_tools.logs.validate import BadValueError

if TYPE_CHECKING:
    from hri_tools.logs.reader import LogReader

MAX_PENDING = 256
#: joint messages are decoded in batches of this many, or sooner when this many
#: frames wait for them
BATCH = 256
BATCH_FRAMES = 8
#: joint states are read this much (log time) beyond the requested range
JOINT_MARGIN_NS = 1_000_000_000


@dataclass(frozen=True)
class DepthFrame:
    """One depth image (read-only ``depth``) with the joint state at its stamp.

    ``depth`` (H, W) is uint16 millimetres or float32 metres (0 = no reading), as
    :func:`~hri_tools.logs.images.depth_array` gives it.

    ``joints`` is the joint state at ``stamp_ns`` (``joints.matched`` False, with a
    reason, when no sample lies within the tolerance on both sides), or None when
    frames were read without joints.
    """

    index: int
    stamp_ns: int
    log_time_ns: int
    frame_id: str
    depth: np.ndarray
    joints: JointMatch | None

    @property
    def depth_mm(self) -> np.ndarray:
        """:attr:`depth` under its former name (uint16 mm unless a ``depth_scale`` other
        than 0.001 was given or the image is 32FC1: then float32 metres)."""
        return self.depth

    @property
    def matched(self) -> bool:
        """True when a joint state was interpolated to this frame."""
        return self.joints is not None and self.joints.matched


def iter_depth_frames(reader: LogReader, topic: str = sch.DEPTH_TOPIC, *,
                      joints_topic: str | None = sch.JOINT_STATES_TOPIC,
                      start_ns: int | None = None, end_ns: int | None = None,
                      tolerance_ns: int = DEFAULT_TOLERANCE_NS,
                      require_camera_info: bool = True,
                      depth_scale: float | None = None) -> Iterator[DepthFrame]:
    """Depth frames of ``topic`` (log time in [start_ns, end_ns)) with joint states.

    ``joints_topic=None`` reads frames alone. The image topic must have its
    ``camera_info`` sibling unless ``require_camera_info`` is False. ``depth_scale``
    (m per unit of a 16UC1 image; None: millimetres) as in
    :func:`~hri_tools.logs.images.depth_array`.
    """
    reader.topic(topic, sch.IMAGE)
    if require_camera_info:
        info_topic = sch.camera_info_topic(topic)
        if info_topic not in reader.topics:
            from hri_tools.logs.errors import LogTopicError

            raise LogTopicError(f"{reader.path}: image topic {topic} has no camera_info "
                                f"({info_topic} missing)")
    if joints_topic is None:
        yield from _frames_alone(reader, topic, start_ns, end_ns, depth_scale)
        return
    reader.topic(joints_topic, sch.JOINT_STATE)
    mt = _Matcher(reader, topic, joints_topic, tolerance_ns, depth_scale)
    lo = None if start_ns is None else start_ns - JOINT_MARGIN_NS
    hi = None if end_ns is None else end_ns + JOINT_MARGIN_NS

    def in_range(log_time: int) -> bool:
        return (start_ns is None or log_time >= start_ns) and \
            (end_ns is None or log_time < end_ns)

    chunks = chunk_groups(reader, [topic, joints_topic], lo, hi)
    if chunks is not None:  # the compiled path (indexed layout)
        for buf, groups in chunks:
            g = groups[joints_topic]
            if not mt.preloaded and len(g.log_time):
                mt.add_joints(g.rows(buf), lambda g=g, buf=buf: [
                    g.message(buf, i) for i in range(len(g.log_time))])
            g = groups[topic]
            for i in range(len(g.log_time)):
                if in_range(int(g.log_time[i])):
                    mt.add_frame(g.message(buf, i))
            yield from mt.emit()
    else:  # through the library: message by message, every channel merged
        batch: list[Any] = []  # joint messages not decoded yet
        for info, m in reader.messages([topic, joints_topic], lo, hi):
            if info.topic == joints_topic:
                if mt.preloaded:
                    continue
                batch.append(m)
                if len(batch) < BATCH and len(mt.pending) < BATCH_FRAMES:
                    continue
                mt.add_joints(None, lambda b=batch: b)
                batch = []
            else:
                if not in_range(m.log_time):
                    continue
                mt.add_frame(m)
            yield from mt.emit()
        if not mt.preloaded:
            mt.add_joints(None, lambda: batch)
    mt.stream.finished = True
    yield from mt.emit()


def _frames_alone(reader: LogReader, topic: str, start_ns: int | None, end_ns: int | None,
                  depth_scale: float | None) -> Iterator[DepthFrame]:
    """Depth frames without joints: the compiled scan on an indexed log, else the library."""
    info = reader.topic(topic)
    chunks = chunk_groups(reader, [topic], start_ns, end_ns)
    if chunks is None:
        messages: Iterator[Any] = (m for _, m in reader.messages([topic], start_ns, end_ns))
    else:
        messages = (g.message(buf, i) for buf, groups in chunks
                    for g in (groups[topic],) for i in range(len(g.log_time)))
    for k, m in enumerate(messages):
        msg = reader.decode(info, m)
        yield DepthFrame(k, msg.stamp_ns, m.log_time, msg.frame_id,
                         depth_array(msg, topic, depth_scale=depth_scale), None)


class _Matcher:
    """Frames waiting for the joint samples that bracket them (module doc)."""

    def __init__(self, reader: LogReader, topic: str, joints_topic: str,
                 tolerance_ns: int, depth_scale: float | None) -> None:
        self.reader = reader
        self.depth_scale = depth_scale
        self.topic = topic
        self.joints_topic = joints_topic
        self.js = reader.topic(joints_topic, sch.JOINT_STATE)
        self.depth = reader.topic(topic)
        self.tolerance_ns = tolerance_ns
        self.stream = JointStream(joints_topic, tolerance_ns)
        self.names_cache: dict = {}
        self.pending: deque[tuple[int, int, str, np.ndarray]] = deque()
        self.preloaded = False
        self.index = 0

    def add_joints(self, rows: np.ndarray | None,
                   messages: Callable[[], list[Any]]) -> None:
        """Joint messages: decoded as one block when they share one layout
        (:mod:`joint_block`; ``rows``: the messages as the rows of one array, when
        they are all as long), else one by one (``messages()``)."""
        try:
            block = decode_rows(rows) if rows is not None else \
                decode_block([bytes(m.data) for m in messages()])
        except CdrError:
            block = None
        except BadValueError as exc:
            raise LogValueError(self.reader.path, self.joints_topic, exc.field,
                                exc.detail) from None
        if block is not None:
            self.stream.add_block(block.stamps_ns, block.names, block.position,
                                  block.velocity)
            return
        for m in messages():
            msg = self.reader.decode(self.js, m, names_cache=self.names_cache)
            self.stream.add(msg.stamp_ns, msg.names, msg.position, msg.velocity)

    def add_frame(self, m: Any) -> None:
        """A depth message; loads the joint states in a pass of their own when frames
        pile up (joint states logged far behind the images)."""
        msg = self.reader.decode(self.depth, m)
        self.pending.append((msg.stamp_ns, m.log_time, msg.frame_id,
                             depth_array(msg, self.topic, depth_scale=self.depth_scale)))
        if len(self.pending) > MAX_PENDING and not self.preloaded:
            self.stream = _preload(self.reader, self.joints_topic, self.tolerance_ns)
            self.preloaded = True

    def emit(self) -> Iterator[DepthFrame]:
        """The frames whose match can no longer change."""
        while self.pending and self.stream.ready(self.pending[0][0]):
            stamp, log_time, frame_id, arr = self.pending.popleft()
            yield DepthFrame(self.index, stamp, log_time, frame_id, arr,
                             self.stream.match(stamp))
            self.index += 1
            if not self.preloaded:
                self.stream.prune(stamp)


def _preload(reader: LogReader, topic: str, tolerance_ns: int) -> JointStream:
    traj = reader.joint_states(topic)
    stream = JointStream(topic, tolerance_ns)
    stream.names = traj.names
    stream.stamps = traj.stamps_ns.tolist()
    stream.positions = list(traj.position)
    stream.velocities = None if traj.velocity is None else list(traj.velocity)
    stream.finished = True
    return stream
