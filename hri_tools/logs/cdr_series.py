"""Many messages of one fixed layout from arrays: ``hri_msgs/msg/ControlStatus`` and
``sensor_msgs/msg/JointState`` series.

When every string and sequence length of a message type is the same in each message
(the joint names of one robot, its segment names), the CDR layout is the same too and
only the numbers change: :class:`SeriesLayout` lays one message out with
:class:`~hri_tools.logs.cdr_encode.CdrBuffer` (by the CDR rules there), recording
where each numeric field lands (a :class:`Slot`), and fills M messages with one numpy
column write per field (as :class:`~hri_tools.logs.cdr_tf.TfLayout` does for
``TFMessage``). Tests decode the output with ``mcap_ros2`` and compare it with
rosbags' serialiser.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np

from hri_tools.logs import schemas as sch
from hri_tools.logs.cdr_encode import CdrBuffer
from hri_tools.logs.cdr_tf import EncodedSeries
from hri_tools.logs.errors import LogWriteError

_NS = 1_000_000_000
_MAX_SEC = 2**31 - 1

#: the per-flag bools of ``ControlStatus``, in schema order, with their bit
#: (:class:`hri_tools.control.status.Status`: the flag values, spelled out so that the
#: logs layer does not import control; tests check them against the enum)
STATUS_FLAGS: tuple[tuple[str, int], ...] = (
    ("near_joint_limit", 1), ("link_obstacle", 2), ("ee_obstacle", 4), ("regulating", 8),
    ("direction_changed", 16), ("velocity_scaled", 32), ("joint_bound", 64),
    ("waypoint_reached", 128), ("singular_stop", 256), ("invalid_value", 512))

#: the float64 scalars of ``ControlStatus``, in schema order
STATUS_SCALARS: tuple[str, ...] = (
    "tau_s", "d_min_cloud_m", "eta_min_m", "d_ee_cloud_m", "d_min_truth_m", "rho_m",
    "eta_lim_m", "position_error_m", "orientation_error_rad", "beta_rad", "gamma_rad",
    "manipulability", "velocity_scale")


class Slot(NamedTuple):
    """Where a numeric field lies in the message: byte ``offset`` (encapsulation header
    included), numpy ``dtype`` and element ``count``."""

    offset: int
    dtype: str
    count: int


class _Marked(CdrBuffer):
    """A :class:`CdrBuffer` that records a :class:`Slot` per numeric field it lays out."""

    __slots__ = ("slots",)

    def __init__(self) -> None:
        super().__init__()
        self.slots: dict[str, Slot] = {}

    def mark(self, name: str, dtype: str, count: int = 1) -> None:
        size = np.dtype(dtype).itemsize
        if count:
            self.align(size)
        self.slots[name] = Slot(self.size, dtype, count)
        self.parts.append(bytes(size * count))
        self.pos += size * count

    def stamped_header(self, frame_id: str) -> None:
        self.mark("sec", "<i4")
        self.mark("nanosec", "<u4")
        self.string(frame_id)

    def f64_seq_slot(self, name: str, count: int) -> None:
        self.u32(count)
        self.mark(name, "<f8", count)


class SeriesLayout:
    """The byte template of one message layout and the :class:`Slot` of each field."""

    def __init__(self, type_name: str, buf: _Marked) -> None:
        self.type_name = type_name
        self.template = np.frombuffer(b"".join(bytes(p) for p in buf.parts), np.uint8)
        self.slots = dict(buf.slots)

    def encode(self, stamps_ns: np.ndarray, columns: Mapping[str, np.ndarray]) -> np.ndarray:
        """M messages (M, size) uint8: header stamps ``stamps_ns`` (M,) ns, and each slot's
        values from ``columns`` ((M,) or (M, count), cast to the slot's dtype)."""
        stamps = np.asarray(stamps_ns, dtype=np.int64).ravel()
        m = len(stamps)
        if np.any(stamps < 0) or np.any(stamps // _NS > _MAX_SEC):
            raise LogWriteError(f"{self.type_name}: stamp outside builtin_interfaces/Time "
                                "(0 .. 2^31-1 s)")
        sec, nsec = np.divmod(stamps, _NS)
        values = {"sec": sec, "nanosec": nsec, **columns}
        out = np.tile(self.template, (m, 1))
        for name, slot in self.slots.items():
            if slot.count == 0:  # an empty sequence: nothing to fill
                continue
            if name not in values:
                raise LogWriteError(f"{self.type_name}: no values for field {name}")
            col = np.asarray(values[name])
            if col.shape not in ((m,), (m, slot.count)) or (col.ndim == 1 and slot.count != 1):
                raise LogWriteError(f"{self.type_name}: field {name}: expected ({m}, "
                                    f"{slot.count}) values, got {col.shape}")
            raw = np.ascontiguousarray(col.reshape(m, slot.count), dtype=slot.dtype)
            nbytes = np.dtype(slot.dtype).itemsize * slot.count
            out[:, slot.offset:slot.offset + nbytes] = raw.view(np.uint8).reshape(m, nbytes)
        return out


def control_status_layout(frame_id: str, joint_names: Sequence[str],
                          segment_names: Sequence[str]) -> SeriesLayout:
    """The layout of ``hri_msgs/msg/ControlStatus`` with these joint and segment names."""
    b = _Marked()
    b.stamped_header(frame_id)
    for name in STATUS_SCALARS:
        b.mark(name, "<f8")
    b.mark("waypoint", "<i4")
    b.mark("status", "<u4")
    for name, _ in STATUS_FLAGS:
        b.mark(name, "u1")
    b.strings([str(n) for n in joint_names])
    b.f64_seq_slot("qdot_cmd", len(joint_names))
    b.strings([str(n) for n in segment_names])
    b.f64_seq_slot("clearance_m", len(segment_names))
    return SeriesLayout(sch.CONTROL_STATUS, b)


def joint_state_layout(names: Sequence[str], *, velocity: bool) -> SeriesLayout:
    """The layout of ``sensor_msgs/msg/JointState`` (empty frame_id, no efforts) with
    these joint names, positions, and velocities when ``velocity``."""
    b = _Marked()
    b.stamped_header("")
    b.strings([str(n) for n in names])
    b.f64_seq_slot("position", len(names))
    b.f64_seq_slot("velocity", len(names) if velocity else 0)
    b.u32(0)  # effort
    return SeriesLayout(sch.JOINT_STATE, b)


def pose_stamped_layout(frame_id: str) -> SeriesLayout:
    """The layout of ``geometry_msgs/msg/PoseStamped`` in ``frame_id``: field ``pose``,
    7 values (x, y, z in m, quaternion x, y, z, w)."""
    b = _Marked()
    b.stamped_header(frame_id)
    b.mark("pose", "<f8", 7)
    return SeriesLayout(sch.POSE_STAMPED, b)


def status_flag_columns(status: np.ndarray) -> dict[str, np.ndarray]:
    """The ``status`` mask (M,) and one bool column per flag of :data:`STATUS_FLAGS`."""
    mask = np.asarray(status).astype(np.int64)
    if np.any(mask < 0) or np.any(mask >= 2**32):
        raise LogWriteError(f"{sch.CONTROL_STATUS}: status mask outside uint32")
    cols: dict[str, np.ndarray] = {"status": mask.astype(np.uint32)}
    for name, bit in STATUS_FLAGS:
        cols[name] = (mask & bit) != 0
    return cols


def series(topic: str, layout: SeriesLayout, stamps_ns: np.ndarray,
           columns: Mapping[str, np.ndarray], *,
           log_times_ns: np.ndarray | None = None) -> EncodedSeries:
    """M messages of ``layout`` on ``topic`` (``LogWriter.write_encoded``); log times
    default to the stamps."""
    stamps = np.asarray(stamps_ns, dtype=np.int64).ravel()
    logs = stamps if log_times_ns is None else np.asarray(log_times_ns, np.int64).ravel()
    if logs.shape != stamps.shape or np.any(logs < 0):
        raise LogWriteError(f"{topic}: {logs.size} log times for {stamps.size} stamps "
                            "(each >= 0)")
    rows = layout.encode(stamps, columns)
    return EncodedSeries(topic, layout.type_name, stamps.tolist(), logs.tolist(), rows)
