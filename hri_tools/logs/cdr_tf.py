"""``tf2_msgs/msg/TFMessage`` in bulk: many messages of one frame list from arrays.

A robot's ``/tf`` repeats the same (parent, child) frames in every message, so
the CDR layout (string lengths, padding, field offsets) is the same each time and
only the stamps and the seven pose values change. :class:`TfLayout` lays the
message out once (with :class:`~hri_tools.logs.cdr_encode.CdrBuffer`, by the CDR
rules there) as a byte template; :func:`tf_message` fills one message with
``struct.pack_into`` at the known offsets, :meth:`TfLayout.encode` fills M
messages with a few numpy column writes (the poses from
:func:`~hri_tools.logs.cdr_encode.pose_rows`, checked as the readers check them).
Tests check the bytes against rosbags' serialiser.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from hri_tools.logs.cdr_encode import POSE, STAMP, CdrBuffer, pose_rows, pose_values, split_stamp
from hri_tools.logs.errors import LogWriteError
from hri_tools.logs.writer_checks import check_poses

_NS = 1_000_000_000
_MAX_SEC = 2**31 - 1


class TfLayout:
    """The CDR byte layout of a ``TFMessage`` with transforms ``frames`` = [(parent, child)]."""

    def __init__(self, frames: Sequence[tuple[str, str]]) -> None:
        self.frames = tuple((str(p), str(c)) for p, c in frames)
        b = CdrBuffer()
        b.u32(len(self.frames))
        stamp_at, pose_at = [], []
        for parent, child in self.frames:
            b.align(4)
            stamp_at.append(b.size)
            b.pack(STAMP, 4, 0, 0)
            b.string(parent)
            b.string(child)
            b.align(8)
            pose_at.append(b.size)
            b.pack(POSE, 8, *([0.0] * 7))
        self._bytes = b"".join(bytes(p) for p in b.parts)
        self.template = np.frombuffer(self._bytes, np.uint8)
        self._stamp_at = stamp_at
        self._pose_at = pose_at

    def encode_one(self, stamps_ns: Sequence[int], poses: Sequence[Sequence[float]]
                   ) -> bytearray:
        """One message: transform i stamped ``stamps_ns[i]`` (ns) with ROS pose ``poses[i]``
        (x, y, z, qx, qy, qz, qw)."""
        out = bytearray(self._bytes)
        for a, b, t, p in zip(self._stamp_at, self._pose_at, stamps_ns, poses, strict=True):
            STAMP.pack_into(out, a, *split_stamp(t))
            POSE.pack_into(out, b, *p)
        return out

    @property
    def size(self) -> int:
        """Bytes per message (encapsulation header included)."""
        return int(self.template.size)

    def encode(self, stamps_ns: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """M messages, (M, size) uint8: ``stamps_ns`` (M, n) ns, ``poses`` (M, n, 7) ROS poses
        (x, y, z in m, quaternion x, y, z, w) of each child in its parent."""
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        poses = np.asarray(poses, dtype="<f8")
        m, n = len(stamps), len(self.frames)
        if stamps.shape != (m, n) or poses.shape != (m, n, 7):
            raise LogWriteError(f"TFMessage of {n} transforms: got stamps {stamps.shape}, "
                                f"poses {poses.shape}")
        sec, nsec = np.divmod(stamps, _NS)
        if np.any(stamps < 0) or np.any(sec > _MAX_SEC):
            raise LogWriteError("stamp outside builtin_interfaces/Time (0 .. 2^31-1 s)")
        out = np.tile(self.template, (m, 1))
        stamp_bytes = np.empty((m, n, 2), "<u4")
        stamp_bytes[..., 0] = sec.astype("<i4").view("<u4")
        stamp_bytes[..., 1] = nsec
        stamp_u8 = stamp_bytes.view(np.uint8).reshape(m, n, 8)
        pose_u8 = np.ascontiguousarray(poses).view(np.uint8).reshape(m, n, 56)
        for i in range(n):
            a, b = self._stamp_at[i], self._pose_at[i]
            out[:, a:a + 8] = stamp_u8[:, i]
            out[:, b:b + 56] = pose_u8[:, i]
        return out


_LAYOUTS: dict[tuple[tuple[str, str], ...], TfLayout] = {}


def layout(frames: Sequence[tuple[str, str]]) -> TfLayout:
    """The (cached) :class:`TfLayout` of ``frames``."""
    key = tuple((str(p), str(c)) for p, c in frames)
    found = _LAYOUTS.get(key)
    if found is None:
        if len(_LAYOUTS) >= 256:  # many distinct frame lists: keep the cache bounded
            _LAYOUTS.clear()
        found = _LAYOUTS[key] = TfLayout(key)
    return found


def tf_message(stamps_ns: Sequence[int], transforms: Sequence[tuple[str, str, np.ndarray]]
               ) -> bytearray:
    """One ``tf2_msgs/msg/TFMessage``: a ``TransformStamped`` per (parent, child, T) and
    stamp (ns); T a 4x4 pose of child in parent, or a (7,) ROS pose copied as it is."""
    return layout([(p, c) for p, c, _ in transforms]).encode_one(
        stamps_ns, [pose_values(T) for _, _, T in transforms])


class EncodedSeries(NamedTuple):
    """Messages of one topic encoded in bulk, one row each (``LogWriter.write_encoded``)."""

    topic: str
    type_name: str
    stamps_ns: list[int]
    log_times_ns: list[int]
    rows: np.ndarray  # (M, size) uint8


def encode_tf_series(stamps_ns: Sequence[int] | np.ndarray, frames: Sequence[tuple[str, str]],
                     transforms: np.ndarray, *, topic: str,
                     log_times_ns: Sequence[int] | None = None) -> EncodedSeries:
    """M messages on ``topic``: message m holds ``transforms[m]`` ((n, 4, 4) pose of each
    child of ``frames`` in its parent, or (n, 7) ROS poses), all stamped ``stamps_ns[m]``
    (ns); ``log_times_ns`` default to the stamps. A pose the readers would refuse raises
    :class:`~hri_tools.logs.writer_checks.WriteValueError` naming message and frames."""
    stamps = np.asarray(stamps_ns, dtype=np.int64).ravel()
    X = np.asarray(transforms, dtype=float)
    key = tuple((str(p), str(c)) for p, c in frames)
    m, n = len(stamps), len(key)
    if X.shape not in ((m, n, 4, 4), (m, n, 7)):
        raise LogWriteError(f"{topic}: expected transforms ({m}, {n}, 4, 4) or "
                            f"({m}, {n}, 7) for {m} stamps and {n} frames, got {X.shape}")

    def where(i: int) -> str:
        return f"{topic}: message {i // n}: {key[i % n][0]}->{key[i % n][1]}"

    check_poses(X.reshape(m * n, *X.shape[2:]), where)
    logs = stamps if log_times_ns is None else np.asarray(log_times_ns, np.int64).ravel()
    if logs.shape != stamps.shape or np.any(logs < 0):
        raise LogWriteError(f"{topic}: {logs.size} log times for {m} stamps (each >= 0)")
    rows = layout(key).encode(np.repeat(stamps[:, None], n, axis=1), pose_rows(X))
    return EncodedSeries(topic, "tf2_msgs/msg/TFMessage", stamps.tolist(), logs.tolist(), rows)
