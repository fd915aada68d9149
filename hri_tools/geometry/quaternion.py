"""Unit quaternions q = (q_s, q_v), scalar first, as in Appendix B.

Arrays have shape (4,): ``[q_s, q_vx, q_vy, q_vz]``. The product is Hamilton's
(B.8), so that ``to_matrix(product(a, b)) == to_matrix(a) @ to_matrix(b)``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.transforms import skew

Array = NDArray[np.float64]


def normalize(q: ArrayLike) -> Array:
    """Scale q to unit norm (B.2)."""
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q)
    if not np.isfinite(n) or n == 0.0:
        raise ValueError("quaternion of zero or non-finite norm")
    return q / n


def from_axis_angle(axis: ArrayLike, angle: float) -> Array:
    """q_s = cos(ϑ/2), q_v = sin(ϑ/2) r, eq. (B.1); ``axis`` is normalised."""
    r = np.asarray(axis, dtype=float)
    r = r / np.linalg.norm(r)
    return np.concatenate(([np.cos(angle / 2.0)], np.sin(angle / 2.0) * r))


def to_matrix(q: ArrayLike) -> Array:
    """Rotation matrix R = (2q_s² − 1) I + 2 (q_v q_vᵀ + q_s Q(q_v)), eq. (B.3)."""
    q = np.asarray(q, dtype=float)
    qs, qv = q[0], q[1:]
    return (2.0 * qs * qs - 1.0) * np.eye(3) + 2.0 * (np.outer(qv, qv) + qs * skew(qv))


def from_matrix(R: ArrayLike) -> Array:
    """Quaternion of a rotation matrix with q_s ≥ 0, eqs. (B.5)-(B.6).

    (B.5)-(B.6) take square roots of the diagonal combinations, which loses half
    the digits where a combination is near zero. The same quaternion (same signs,
    q_s ≥ 0) is computed here by Shepperd's method: the largest of the four
    combinations sets one component by a square root and the others follow from
    the off-diagonal terms, so every component keeps full precision.
    """
    R = np.asarray(R, dtype=float)
    (r11, r12, r13), (r21, r22, r23), (r31, r32, r33) = R[:3, :3].tolist()
    t = r11 + r22 + r33
    # 4 q_i² − 1 for i = s, x, y, z: (B.5)-(B.6) before the square root.
    k, big = 0, t
    for i, c in enumerate((2 * r11 - t, 2 * r22 - t, 2 * r33 - t), 1):
        if c > big:
            k, big = i, c
    if k == 0:
        s = 2.0 * math.sqrt(max(1.0 + t, 0.0))
        q = (s / 4.0, (r32 - r23) / s, (r13 - r31) / s, (r21 - r12) / s)
    elif k == 1:
        s = 2.0 * math.sqrt(max(1.0 + r11 - r22 - r33, 0.0))
        q = ((r32 - r23) / s, s / 4.0, (r12 + r21) / s, (r13 + r31) / s)
    elif k == 2:
        s = 2.0 * math.sqrt(max(1.0 + r22 - r11 - r33, 0.0))
        q = ((r13 - r31) / s, (r12 + r21) / s, s / 4.0, (r23 + r32) / s)
    else:
        s = 2.0 * math.sqrt(max(1.0 + r33 - r11 - r22, 0.0))
        q = ((r21 - r12) / s, (r13 + r31) / s, (r23 + r32) / s, s / 4.0)
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if q[0] < 0.0:
        n = -n
    return np.array([q[0] / n, q[1] / n, q[2] / n, q[3] / n])


def inverse(q: ArrayLike) -> Array:
    """q⁻¹ = (q_s, −q_v), eq. (B.7)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate(([q[0]], -q[1:]))


def product(a: ArrayLike, b: ArrayLike) -> Array:
    """Quaternion product a * b, eq. (B.8)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    s = a[0] * b[0] - a[1:] @ b[1:]
    v = a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:])
    return np.concatenate(([s], v))


def orientation_error(q_d: ArrayLike, q: ArrayLike) -> Array:
    """Orientation error e_o = e_qv = q_s q_vd − q_sd q_v − Q(q_vd) q_v, eq. (3.17).

    This is the vector part of e_q = q_d * q⁻¹. [resolved] Double cover: the
    sign of e_q is taken so that e_qs ≥ 0 (the shorter rotation), so q and −q
    (and q_d and −q_d) give the same error.
    """
    sd, xd, yd, zd = np.asarray(q_d, dtype=float).tolist()
    s, x, y, z = np.asarray(q, dtype=float).tolist()
    e_qs = sd * s + xd * x + yd * y + zd * z
    # q_s q_vd − q_sd q_v − q_vd × q_v, written out (this runs every control cycle)
    ex = s * xd - sd * x - (yd * z - zd * y)
    ey = s * yd - sd * y - (zd * x - xd * z)
    ez = s * zd - sd * z - (xd * y - yd * x)
    if e_qs < 0.0:
        return np.array([-ex, -ey, -ez])
    return np.array([ex, ey, ez])


def angle_between(a: ArrayLike, b: ArrayLike) -> float:
    """Rotation angle (rad, in [0, π]) taking orientation b to orientation a."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    c = abs(float(a @ b)) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(2.0 * np.arccos(min(c, 1.0)))
