"""Hand-written little-endian CDR encoders for the message types of a log.

The generic serialisers (``mcap_ros2``, ``rosbags``) walk the message
definition field by field and copy every array; these build the few fields of
each type with :mod:`struct` and hand the large arrays (image data, point
data) over as buffers, so that the only copy of a depth image is the one into
the chunk. Layout: 4-byte encapsulation header ``00 01 00 00`` (CDR, little
endian), then the fields, each primitive aligned to its size counted from the
end of the encapsulation header; sequences are a ``uint32`` count followed by
the elements (aligned only when there is at least one); strings are a
``uint32`` length including the terminating NUL, then the bytes and the NUL.
Tests check every encoder byte for byte against ``rosbags`` and decode the
output with ``mcap_ros2``.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np

from hri_tools.geometry import quaternion
from hri_tools.logs.errors import LogWriteError

ENCAPSULATION = b"\x00\x01\x00\x00"
_ZEROS = tuple(b"\x00" * n for n in range(8))
_U32 = struct.Struct("<I")
#: ``builtin_interfaces/Time`` (sec int32, nanosec uint32)
STAMP = struct.Struct("<iI")
_MAX_SEC = 2**31 - 1


class CdrBuffer:
    """Pieces of one CDR message and the current offset (after the encapsulation header)."""

    __slots__ = ("parts", "pos")

    def __init__(self) -> None:
        self.parts: list[bytes | memoryview] = [ENCAPSULATION]
        self.pos = 0

    @property
    def size(self) -> int:
        """Bytes of the message so far, encapsulation header included."""
        return self.pos + 4

    def align(self, n: int) -> None:
        """Pad with zeros to a multiple of ``n`` bytes."""
        pad = -self.pos % n
        if pad:
            self.parts.append(_ZEROS[pad])
            self.pos += pad

    def raw(self, data: bytes | memoryview, alignment: int = 1) -> None:
        """Append bytes already laid out (``alignment``: of their first element)."""
        if alignment > 1:
            self.align(alignment)
        self.parts.append(data)
        self.pos += len(data) if isinstance(data, bytes) else data.nbytes

    def pack(self, st: struct.Struct, alignment: int, *values: object) -> None:
        """Append ``st.pack(*values)`` aligned to ``alignment``."""
        self.align(alignment)
        self.parts.append(st.pack(*values))
        self.pos += st.size

    def u32(self, value: int) -> None:
        """A ``uint32``."""
        self.pack(_U32, 4, value)

    def string(self, text: str) -> None:
        """A ``string``."""
        data = text.encode() + b"\x00"
        self.pack(_U32, 4, len(data))
        self.parts.append(data)
        self.pos += len(data)

    def strings(self, texts: Sequence[str]) -> None:
        """A ``string[]``."""
        self.u32(len(texts))
        for text in texts:
            self.string(text)

    def f64_seq(self, values: np.ndarray) -> None:
        """A ``float64[]`` from a 1-D float array."""
        self.u32(len(values))
        if len(values):
            self.raw(np.ascontiguousarray(values, dtype="<f8").tobytes(), 8)

    def f64_fixed(self, values: np.ndarray) -> None:
        """A ``float64[N]`` (no count)."""
        self.raw(np.ascontiguousarray(values, dtype="<f8").tobytes(), 8)

    def u8_seq(self, data: memoryview) -> None:
        """A ``uint8[]`` whose bytes are ``data`` (a contiguous buffer, not copied here)."""
        self.u32(data.nbytes)
        self.parts.append(data)
        self.pos += data.nbytes

    def header(self, stamp_ns: int, frame_id: str) -> None:
        """A ``std_msgs/Header``: stamp (sec, nanosec) and frame_id."""
        self.pack(STAMP, 4, *split_stamp(stamp_ns))
        self.string(frame_id)


def split_stamp(stamp_ns: int) -> tuple[int, int]:
    """Nanoseconds -> (sec, nanosec) of a ``builtin_interfaces/Time``."""
    stamp_ns = int(stamp_ns)
    if stamp_ns < 0 or stamp_ns // 1_000_000_000 > _MAX_SEC:
        raise LogWriteError(f"stamp {stamp_ns} ns is outside builtin_interfaces/Time")
    return stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000


def _array_bytes(array: np.ndarray, dtype: str) -> memoryview:
    a = np.ascontiguousarray(array, dtype=dtype)
    if a.size == 0:  # memoryview cannot cast a view with a zero in its shape
        return memoryview(b"")
    return memoryview(a).cast("B")


def image(stamp_ns: int, frame_id: str, array: np.ndarray, encoding: str) -> CdrBuffer:
    """``sensor_msgs/msg/Image`` of a (H, W) or (H, W, C) array (already checked)."""
    h, w = array.shape[:2]
    step = array.nbytes // h if h else 0
    b = CdrBuffer()
    b.header(stamp_ns, frame_id)
    b.pack(_HW, 4, h, w)
    b.string(encoding)
    b.parts.append(b"\x00")  # is_bigendian
    b.pos += 1
    b.u32(step)
    b.u8_seq(_array_bytes(array, array.dtype.newbyteorder("<").str))
    return b


_HW = struct.Struct("<II")
_TAIL_INFO = struct.Struct("<IIIIIIB")  # binning_x, binning_y, roi (x, y, h, w, do_rectify)


def camera_info(stamp_ns: int, frame_id: str, width: int, height: int, K: np.ndarray,
                P: np.ndarray, d: np.ndarray, distortion_model: str = "plumb_bob"
                ) -> CdrBuffer:
    """``sensor_msgs/msg/CameraInfo``: K (3x3), R = I, P (3x4), d, no binning, empty ROI."""
    b = CdrBuffer()
    b.header(stamp_ns, frame_id)
    b.pack(_HW, 4, height, width)
    b.string(distortion_model)
    b.f64_seq(np.asarray(d, dtype=float).ravel())
    b.f64_fixed(np.asarray(K, dtype=float).ravel())
    b.f64_fixed(np.eye(3).ravel())
    b.f64_fixed(np.asarray(P, dtype=float).ravel())
    b.pack(_TAIL_INFO, 4, 0, 0, 0, 0, 0, 0, 0)
    return b


def joint_state(stamp_ns: int, names_cdr: bytes, position: np.ndarray, velocity: np.ndarray,
                effort: np.ndarray) -> CdrBuffer:
    """``sensor_msgs/msg/JointState`` with an empty frame_id; ``names_cdr`` from :func:`names`.

    The encoded ``string[]`` only needs 4-byte alignment, so it is cached per name list.
    """
    b = CdrBuffer()
    b.header(stamp_ns, "")
    b.raw(names_cdr, 4)
    for values in (position, velocity, effort):
        b.f64_seq(values)
    return b


def names(texts: Sequence[str]) -> bytes:
    """The ``string[]`` encoding of ``texts`` (starting 4-aligned), for :func:`joint_state`."""
    b = CdrBuffer()
    b.strings(texts)
    return b"".join(bytes(p) for p in b.parts[1:])


_VEC3 = struct.Struct("<3d")
#: ``geometry_msgs/Pose`` (x, y, z, qx, qy, qz, qw) float64
POSE = struct.Struct("<7d")


def pose_values(T: np.ndarray) -> tuple[float, ...]:
    """(x, y, z, qx, qy, qz, qw) of a 4x4 homogeneous transform (ROS order: scalar last);
    a (7,) array is already that and is passed through unchanged."""
    if T.shape == (7,):
        return tuple(float(x) for x in T)
    q = quaternion.from_matrix(T[:3, :3])  # scalar first, (B.5)-(B.6)
    p = T[:3, 3]
    return (float(p[0]), float(p[1]), float(p[2]),
            float(q[1]), float(q[2]), float(q[3]), float(q[0]))


def pose_rows(T: np.ndarray) -> np.ndarray:
    """(..., 7) ROS poses (x, y, z, qx, qy, qz, qw) of (..., 4, 4) homogeneous transforms,
    quaternions by :func:`hri_tools.geometry.quaternion.from_matrices` (eqs. (B.5)-(B.6)):
    row for row the values of :func:`pose_values`, bit for bit. A (..., 7) array is
    already poses and is returned as it is."""
    T = np.asarray(T, dtype=np.float64)
    if T.shape[-1:] == (7,):
        return T
    q = quaternion.from_matrices(T[..., :3, :3])
    out = np.empty((*T.shape[:-2], 7))
    out[..., :3] = T[..., :3, 3]
    out[..., 3:6] = q[..., 1:]
    out[..., 6] = q[..., 0]
    return out


def pose_stamped(stamp_ns: int, frame_id: str, T: np.ndarray) -> CdrBuffer:
    """``geometry_msgs/msg/PoseStamped``."""
    b = CdrBuffer()
    b.header(stamp_ns, frame_id)
    b.pack(POSE, 8, *pose_values(T))
    return b


def pose_array(stamp_ns: int, frame_id: str, poses: Sequence[np.ndarray]) -> CdrBuffer:
    """``geometry_msgs/msg/PoseArray``."""
    b = CdrBuffer()
    b.header(stamp_ns, frame_id)
    b.u32(len(poses))
    for T in poses:
        b.pack(POSE, 8, *pose_values(T))
    return b


_TARGET_A = struct.Struct("<3d")
_BOOL = struct.Struct("<?")


def target_observation(stamp_ns: int, frame_id: str, valid: bool, reason: str, u: float,
                       v: float, area: float, position: np.ndarray | None) -> CdrBuffer:
    """``hri_msgs/msg/TargetObservation`` (schema in :mod:`hri_tools.logs.schemas`)."""
    b = CdrBuffer()
    b.header(stamp_ns, frame_id)
    b.pack(_BOOL, 1, bool(valid))
    b.string(reason)
    b.pack(_TARGET_A, 8, float(u), float(v), float(area))
    b.pack(_BOOL, 1, position is not None)
    p = (0.0, 0.0, 0.0) if position is None else tuple(float(x) for x in position)
    b.pack(_VEC3, 8, *p)
    return b


def string_message(text: str) -> CdrBuffer:
    """``std_msgs/msg/String``."""
    b = CdrBuffer()
    b.string(text)
    return b


FLOAT32 = 7


def point_cloud2(stamp_ns: int, frame_id: str, field_names: Sequence[str],
                 data: np.ndarray, is_dense: bool) -> CdrBuffer:
    """``sensor_msgs/msg/PointCloud2``, unorganised (height 1), float32 fields in order.

    ``data`` is a C-contiguous (N, len(field_names)) float32 array.
    """
    n = data.shape[0]
    point_step = 4 * len(field_names)
    b = CdrBuffer()
    b.header(stamp_ns, frame_id)
    b.pack(_HW, 4, 1, n)
    b.u32(len(field_names))
    for i, name in enumerate(field_names):
        b.string(name)
        b.align(4)
        b.parts.append(_U32.pack(4 * i))
        b.parts.append(bytes([FLOAT32]))
        b.pos += 5
        b.u32(1)
    b.pack(_BOOL, 1, False)  # is_bigendian
    b.pack(_HW, 4, point_step, point_step * n)
    b.u8_seq(_array_bytes(data, "<f4"))
    b.pack(_BOOL, 1, bool(is_dense))
    return b
