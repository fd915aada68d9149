"""Hand-written CDR decoders (little endian) for the message types of a log.

Each decoder reads a message's bytes with :func:`struct.unpack_from` and
returns plain tuples / small dataclasses; image and point data come back as
:class:`memoryview` slices of the message (no copy). Alignment is counted from
the end of the 4-byte encapsulation header. Decoding errors (a message cut
short, a big-endian message) raise :class:`CdrError`, which the reader turns
into a :class:`~hri_tools.logs.errors.LogFormatError` naming the topic.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hri_tools.logs.validate import pose7

_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
_HW = struct.Struct("<II")
_F64x7 = struct.Struct("<7d")
_F64x3 = struct.Struct("<3d")


class CdrError(ValueError):
    """A message's bytes do not decode as its type."""


class Cursor:
    """Read position in one CDR message (offsets relative to the encapsulation end)."""

    __slots__ = ("buf", "end", "pos")

    def __init__(self, data: memoryview | bytes) -> None:
        buf = memoryview(data)
        if buf.nbytes < 4:
            raise CdrError("message shorter than its CDR header")
        if buf[1] != 1:
            raise CdrError(f"unsupported CDR encapsulation {bytes(buf[:2]).hex()} "
                           "(only little-endian CDR)")
        self.buf = buf[4:]
        self.end = self.buf.nbytes
        self.pos = 0

    def align(self, n: int) -> None:
        """Skip padding to a multiple of ``n``."""
        self.pos += -self.pos % n

    def unpack(self, st: struct.Struct, alignment: int) -> tuple:
        """Unpack ``st`` at the next ``alignment`` boundary."""
        self.pos += -self.pos % alignment
        if self.pos + st.size > self.end:
            raise CdrError("message cut short")
        out = st.unpack_from(self.buf, self.pos)
        self.pos += st.size
        return out

    def u32(self) -> int:
        """A ``uint32``."""
        return self.unpack(_U32, 4)[0]

    def u8(self) -> int:
        """A ``uint8`` / ``bool``."""
        if self.pos >= self.end:
            raise CdrError("message cut short")
        value = self.buf[self.pos]
        self.pos += 1
        return value

    def string(self) -> str:
        """A ``string``."""
        n = self.u32()
        if n == 0 or self.pos + n > self.end:
            raise CdrError("bad string length")
        text = bytes(self.buf[self.pos:self.pos + n - 1]).decode("utf-8", "replace")
        self.pos += n
        return text

    def bytes_view(self, n: int, alignment: int = 1) -> memoryview:
        """The next ``n`` bytes (a view)."""
        self.pos += -self.pos % alignment
        if self.pos + n > self.end:
            raise CdrError("message cut short")
        view = self.buf[self.pos:self.pos + n]
        self.pos += n
        return view

    def f64_seq(self) -> np.ndarray:
        """A ``float64[]`` (a copy: small arrays)."""
        n = self.u32()
        if n == 0:
            return np.zeros(0)
        return np.frombuffer(self.bytes_view(8 * n, 8), dtype="<f8").astype(float)

    def f64_fixed(self, n: int) -> np.ndarray:
        """A ``float64[n]``."""
        return np.frombuffer(self.bytes_view(8 * n, 8), dtype="<f8").astype(float)

    def header(self) -> tuple[int, str]:
        """A ``std_msgs/Header`` -> (stamp_ns, frame_id)."""
        sec, nsec = self.unpack(_STAMP, 4)
        return sec * 1_000_000_000 + nsec, self.string()


@dataclass(frozen=True)
class ImageMsg:
    """``sensor_msgs/msg/Image`` with its data as a view."""

    stamp_ns: int
    frame_id: str
    height: int
    width: int
    encoding: str
    is_bigendian: bool
    step: int
    data: memoryview


def image(data: memoryview | bytes) -> ImageMsg:
    """Decode a ``sensor_msgs/msg/Image``."""
    c = Cursor(data)
    stamp, frame = c.header()
    h, w = c.unpack(_HW, 4)
    enc = c.string()
    big = bool(c.u8())
    step = c.u32()
    n = c.u32()
    return ImageMsg(stamp, frame, h, w, enc, big, step, c.bytes_view(n))


class RegionOfInterest(NamedTuple):
    """``sensor_msgs/msg/RegionOfInterest`` (px of the full-resolution image); all zero
    (or the whole image) is the full image."""

    x_offset: int
    y_offset: int
    height: int
    width: int
    do_rectify: bool


#: the ROI of a CameraInfo that has none (all zero: the whole image)
FULL_IMAGE = RegionOfInterest(0, 0, 0, 0, False)


@dataclass(frozen=True)
class CameraInfoMsg:
    """``sensor_msgs/msg/CameraInfo``: size (px), distortion, K, R, P, binning and ROI."""

    stamp_ns: int
    frame_id: str
    height: int
    width: int
    distortion_model: str
    d: np.ndarray
    K: np.ndarray
    R: np.ndarray
    P: np.ndarray
    binning_x: int = 0  # 0 and 1: no binning
    binning_y: int = 0
    roi: RegionOfInterest = FULL_IMAGE


_BIN_ROI = struct.Struct("<6I")  # binning_x, binning_y, roi x_offset, y_offset, height, width


def camera_info(data: memoryview | bytes) -> CameraInfoMsg:
    """Decode a ``sensor_msgs/msg/CameraInfo``: header, height, width, distortion_model,
    d, K, R, P, binning_x, binning_y, roi (x_offset, y_offset, height, width, do_rectify)."""
    c = Cursor(data)
    stamp, frame = c.header()
    h, w = c.unpack(_HW, 4)
    model = c.string()
    d = c.f64_seq()
    K = c.f64_fixed(9).reshape(3, 3)
    R = c.f64_fixed(9).reshape(3, 3)
    P = c.f64_fixed(12).reshape(3, 4)
    bx, by, rx, ry, rh, rw = c.unpack(_BIN_ROI, 4)
    roi = RegionOfInterest(rx, ry, rh, rw, bool(c.u8()))
    return CameraInfoMsg(stamp, frame, h, w, model, d, K, R, P, bx, by, roi)


@dataclass(frozen=True)
class JointStateMsg:
    """``sensor_msgs/msg/JointState``."""

    stamp_ns: int
    frame_id: str
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def joint_state(data: memoryview | bytes,
                names_cache: dict[bytes, tuple[tuple[str, ...], int]] | None = None
                ) -> JointStateMsg:
    """Decode a ``sensor_msgs/msg/JointState``.

    ``names_cache`` maps the raw bytes of the name list to the decoded names, so
    that a log repeating the same names decodes them once.
    """
    c = Cursor(data)
    stamp, frame = c.header()
    c.align(4)
    start = c.pos
    names: tuple[str, ...] | None = None
    if names_cache:
        # the name block is the same length as last time in almost every log
        for raw, (cached, length) in names_cache.items():
            if bytes(c.buf[start:start + length]) == raw:
                names, c.pos = cached, start + length
                break
    if names is None:
        n = c.u32()
        names = tuple(c.string() for _ in range(n))
        if names_cache is not None:
            names_cache[bytes(c.buf[start:c.pos])] = (names, c.pos - start)
    return JointStateMsg(stamp, frame, names, c.f64_seq(), c.f64_seq(), c.f64_seq())


def _pose(c: Cursor) -> np.ndarray:
    values = c.unpack(_F64x7, 8)
    pose7(values)  # finite, non-zero quaternion (raises validate.BadValueError)
    return pose_matrix(values)


def pose_matrix(values: tuple[float, ...]) -> np.ndarray:
    """T (4×4) of a pose (x, y, z, qx, qy, qz, qw): R = (2q_s² − 1) I + 2 (q_v q_vᵀ +
    q_s Q(q_v)), eq. (B.3), of the normalised quaternion (B.2), in plain floats (a TF
    message holds tens of poses), bit for bit what :func:`quaternion.to_matrix` of
    :func:`quaternion.normalize` gives (the norm as numpy's, the same operations)."""
    x, y, z, qx, qy, qz, qw = values
    q = np.array((qw, qx, qy, qz))
    n = float(np.sqrt(q.dot(q)))  # np.linalg.norm's own
    s, a, b, d = qw / n, qx / n, qy / n, qz / n
    c = 2.0 * s * s - 1.0
    return np.array(((c + 2.0 * (a * a), 2.0 * (a * b - s * d), 2.0 * (a * d + s * b), x),
                     (2.0 * (a * b + s * d), c + 2.0 * (b * b), 2.0 * (b * d - s * a), y),
                     (2.0 * (a * d - s * b), 2.0 * (b * d + s * a), c + 2.0 * (d * d), z),
                     (0.0, 0.0, 0.0, 1.0)))


@dataclass(frozen=True)
class TransformMsg:
    """One ``geometry_msgs/TransformStamped``: T is the pose of ``child`` in ``parent``."""

    stamp_ns: int
    parent: str
    child: str
    T: np.ndarray


def tf_message(data: memoryview | bytes) -> list[TransformMsg]:
    """Decode a ``tf2_msgs/msg/TFMessage``."""
    c = Cursor(data)
    out = []
    for _ in range(c.u32()):
        stamp, parent = c.header()
        child = c.string()
        out.append(TransformMsg(stamp, parent, child, _pose(c)))
    return out


def pose_stamped(data: memoryview | bytes) -> tuple[int, str, np.ndarray]:
    """Decode a ``geometry_msgs/msg/PoseStamped`` -> (stamp_ns, frame_id, T 4x4)."""
    c = Cursor(data)
    stamp, frame = c.header()
    return stamp, frame, _pose(c)


def pose_array(data: memoryview | bytes) -> tuple[int, str, list[np.ndarray]]:
    """Decode a ``geometry_msgs/msg/PoseArray`` -> (stamp_ns, frame_id, [T 4x4])."""
    c = Cursor(data)
    stamp, frame = c.header()
    return stamp, frame, [_pose(c) for _ in range(c.u32())]


@dataclass(frozen=True)
class TargetObservationMsg:
    """``hri_msgs/msg/TargetObservation``."""

    stamp_ns: int
    frame_id: str
    valid: bool
    reason: str
    u: float
    v: float
    area: float
    position: np.ndarray | None


def target_observation(data: memoryview | bytes) -> TargetObservationMsg:
    """Decode a ``hri_msgs/msg/TargetObservation``."""
    c = Cursor(data)
    stamp, frame = c.header()
    valid = bool(c.u8())
    reason = c.string()
    u, v, area = c.unpack(_F64x3, 8)
    has = bool(c.u8())
    p = np.array(c.unpack(_F64x3, 8))
    return TargetObservationMsg(stamp, frame, valid, reason, u, v, area, p if has else None)


@dataclass(frozen=True)
class PointCloud2Msg:
    """``sensor_msgs/msg/PointCloud2`` with its data as a view."""

    stamp_ns: int
    frame_id: str
    height: int
    width: int
    fields: tuple[tuple[str, int, int, int], ...]  # name, offset, datatype, count
    is_bigendian: bool
    point_step: int
    row_step: int
    data: memoryview
    is_dense: bool


def point_cloud2(data: memoryview | bytes) -> PointCloud2Msg:
    """Decode a ``sensor_msgs/msg/PointCloud2``."""
    c = Cursor(data)
    stamp, frame = c.header()
    h, w = c.unpack(_HW, 4)
    fields = []
    for _ in range(c.u32()):
        name = c.string()
        offset = c.u32()
        datatype = c.u8()
        count = c.u32()
        fields.append((name, offset, datatype, count))
    big = bool(c.u8())
    point_step, row_step = c.unpack(_HW, 4)
    payload = c.bytes_view(c.u32())
    dense = bool(c.u8())
    return PointCloud2Msg(stamp, frame, h, w, tuple(fields), big, point_step, row_step,
                          payload, dense)


def header_only(data: memoryview | bytes) -> tuple[int, str]:
    """(stamp_ns, frame_id) of any message that starts with a ``std_msgs/Header``."""
    return Cursor(data).header()
