"""Values read from a log, checked once at the boundary: finite, in range, sizes capped.

Every reader of a log (:class:`~hri_tools.logs.reader.LogReader`, the frame and
joint-block readers) and ``hri doctor`` call these same functions, so that doctor
fails exactly what the other commands refuse. A check raises :class:`BadValueError`
naming the field; the reader turns it into a
:class:`~hri_tools.logs.errors.LogValueError` naming the file, topic and log time.

The caps are named here and quoted in the errors.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

#: largest record (any opcode) a log may declare, bytes
MAX_RECORD_BYTES = 1 << 30
#: largest uncompressed chunk, bytes
MAX_CHUNK_BYTES = 1 << 30
#: largest image, width x height pixels (a 4096 x 4096 frame)
MAX_IMAGE_PIXELS = 4096 * 4096
#: largest |joint position| accepted (rad or m); far beyond any real joint's limits
MAX_JOINT_ABS = 1e3
#: largest |joint velocity| accepted (rad/s or m/s)
MAX_JOINT_VELOCITY_ABS = 1e4
#: largest |translation| of a transform or pose accepted, m
MAX_TRANSLATION_ABS = 1e4
#: smallest quaternion norm accepted before normalising (a zero quaternion is no rotation)
MIN_QUATERNION_NORM = 1e-6
#: largest quaternion norm accepted before normalising
MAX_QUATERNION_NORM = 1e6


class BadValueError(ValueError):
    """A value of a message is not finite or out of range; ``field`` names it."""

    def __init__(self, field: str, detail: str) -> None:
        super().__init__(f"{field}: {detail}")
        self.field = field
        self.detail = detail


def _finite(field: str, a: Any) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if not bool(np.isfinite(arr).all()):
        raise BadValueError(field, "not finite (NaN or infinity)")
    return arr


def pose7(values: Sequence[float]) -> float:
    """A pose as (x, y, z, qx, qy, qz, qw): finite, |t| <= MAX_TRANSLATION_ABS,
    quaternion norm in [MIN_QUATERNION_NORM, MAX_QUATERNION_NORM]; returns that norm.

    Plain floats (``math``), not numpy: a TF message holds tens of poses, and this
    runs for each (math.hypot neither overflows nor underflows)."""
    x, y, z, qx, qy, qz, qw = (float(v) for v in values)
    isfinite = math.isfinite
    if not (isfinite(x) and isfinite(y) and isfinite(z)):
        raise BadValueError("translation", "not finite (NaN or infinity)")
    if not (isfinite(qx) and isfinite(qy) and isfinite(qz) and isfinite(qw)):
        raise BadValueError("rotation", "not finite (NaN or infinity)")
    if max(abs(x), abs(y), abs(z)) > MAX_TRANSLATION_ABS:
        raise BadValueError("translation", f"beyond {MAX_TRANSLATION_ABS:g} m")
    norm = math.hypot(qx, qy, qz, qw)
    if norm == 0.0:
        raise BadValueError("rotation", "zero quaternion")
    if not isfinite(norm) or not MIN_QUATERNION_NORM <= norm <= MAX_QUATERNION_NORM:
        raise BadValueError("rotation", f"quaternion norm {norm:.3g} outside "
                            f"[{MIN_QUATERNION_NORM:g}, {MAX_QUATERNION_NORM:g}]")
    return norm


def image_size(width: int, height: int) -> None:
    """An image's size: positive, width x height <= MAX_IMAGE_PIXELS."""
    if width <= 0 or height <= 0:
        raise BadValueError("width/height", f"{width}x{height} is empty")
    if width * height > MAX_IMAGE_PIXELS:
        raise BadValueError("width/height", f"{width}x{height} exceeds the cap of "
                       f"{MAX_IMAGE_PIXELS} pixels (MAX_IMAGE_PIXELS)")


def image(msg: Any) -> None:
    """A ``sensor_msgs/Image``: size within the cap, data long enough for it."""
    image_size(msg.width, msg.height)
    if msg.data.nbytes < msg.step * msg.height:
        raise BadValueError("data", f"{msg.data.nbytes} bytes for {msg.height} rows of "
                       f"{msg.step} bytes")


def depth(msg: Any) -> None:
    """A depth image: :func:`image`, and little-endian (big-endian depth is refused)."""
    image(msg)
    if msg.is_bigendian:
        raise BadValueError("is_bigendian", "big-endian depth (expected little-endian 16UC1 mm)")


def camera_info(msg: Any) -> None:
    """A ``sensor_msgs/CameraInfo``: size as :func:`image_size`; K, D, P finite;
    fx, fy > 0."""
    image_size(msg.width, msg.height)
    K = _finite("K", msg.K)
    _finite("D", msg.d)
    _finite("P", msg.P)
    _finite("R", msg.R)
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise BadValueError("K", f"focal lengths fx={K[0, 0]:g}, fy={K[1, 1]:g} not positive")


def joint_arrays(names: tuple[str, ...], position: np.ndarray, velocity: np.ndarray | None,
                 effort: np.ndarray | None = None) -> None:
    """JointState arrays: one position per name (velocity, effort empty or one per name),
    finite, |q| <= MAX_JOINT_ABS, |qdot| <= MAX_JOINT_VELOCITY_ABS (rows of a block too)."""
    n = len(names)
    pos = np.asarray(position)
    if pos.shape[-1] != n:
        raise BadValueError("position", f"{pos.shape[-1]} positions for {n} names")
    for field, arr in (("velocity", velocity), ("effort", effort)):
        if arr is not None and np.asarray(arr).size and np.asarray(arr).shape[-1] != n:
            raise BadValueError(field, f"{np.asarray(arr).shape[-1]} values for {n} names")
    q = _finite("position", pos)
    if q.size and float(np.abs(q).max()) > MAX_JOINT_ABS:
        raise BadValueError("position", f"|q| = {float(np.abs(q).max()):.3g} beyond "
                       f"{MAX_JOINT_ABS:g} (MAX_JOINT_ABS)")
    if velocity is not None and np.asarray(velocity).size:
        v = _finite("velocity", velocity)
        if float(np.abs(v).max()) > MAX_JOINT_VELOCITY_ABS:
            raise BadValueError("velocity", f"beyond {MAX_JOINT_VELOCITY_ABS:g} "
                           "(MAX_JOINT_VELOCITY_ABS)")
    if effort is not None and np.asarray(effort).size:
        _finite("effort", effort)


def joint_state(msg: Any) -> None:
    """A ``sensor_msgs/JointState``: :func:`joint_arrays`, names distinct."""
    if len(set(msg.names)) != len(msg.names):
        raise BadValueError("name", "duplicate joint names")
    joint_arrays(msg.names, msg.position, msg.velocity, msg.effort)


def point_cloud(msg: Any) -> None:
    """A ``sensor_msgs/PointCloud2``: width x height within the image cap."""
    if msg.width * msg.height > MAX_IMAGE_PIXELS:
        raise BadValueError("width/height", f"{msg.width}x{msg.height} exceeds the cap of "
                       f"{MAX_IMAGE_PIXELS} points (MAX_IMAGE_PIXELS)")


def chunk_size(uncompressed: int) -> None:
    """A chunk's declared uncompressed size: at most MAX_CHUNK_BYTES."""
    if uncompressed > MAX_CHUNK_BYTES:
        raise BadValueError("uncompressed_size", f"{uncompressed} bytes exceeds the cap of "
                       f"{MAX_CHUNK_BYTES} (MAX_CHUNK_BYTES)")
