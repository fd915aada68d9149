"""Unit quaternions q = (q_s, q_v), scalar first, as in Appendix B.

Arrays have shape (4,): ``[q_s, q_vx, q_vy, q_vz]``. The product is Hamilton's
(B.8), so that ``to_matrix(product(a, b)) == to_matrix(a) @ to_matrix(b)``.
"""

from __future__ import annotations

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
    t = np.trace(R)
    d = np.array([t, R[0, 0], R[1, 1], R[2, 2]])
    # 4 q_i² for i = s, x, y, z: (B.5)-(B.6) before the square root.
    k = int(np.argmax([t, 2 * d[1] - t, 2 * d[2] - t, 2 * d[3] - t]))
    if k == 0:
        s = 2.0 * np.sqrt(max(1.0 + t, 0.0))
        q = np.array([s / 4.0, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s,
                      (R[1, 0] - R[0, 1]) / s])
    elif k == 1:
        s = 2.0 * np.sqrt(max(1.0 + R[0, 0] - R[1, 1] - R[2, 2], 0.0))
        q = np.array([(R[2, 1] - R[1, 2]) / s, s / 4.0, (R[0, 1] + R[1, 0]) / s,
                      (R[0, 2] + R[2, 0]) / s])
    elif k == 2:
        s = 2.0 * np.sqrt(max(1.0 + R[1, 1] - R[0, 0] - R[2, 2], 0.0))
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4.0,
                      (R[1, 2] + R[2, 1]) / s])
    else:
        s = 2.0 * np.sqrt(max(1.0 + R[2, 2] - R[0, 0] - R[1, 1], 0.0))
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s,
                      (R[1, 2] + R[2, 1]) / s, s / 4.0])
    if q[0] < 0.0:
        q = -q
    return q / np.linalg.norm(q)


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
    q_d = np.asarray(q_d, dtype=float)
    q = np.asarray(q, dtype=float)
    qs, qv = q[0], q[1:]
    qsd, qvd = q_d[0], q_d[1:]
    e_qs = qsd * qs + qvd @ qv
    e_qv = qs * qvd - qsd * qv - np.cross(qvd, qv)
    return -e_qv if e_qs < 0.0 else e_qv


def angle_between(a: ArrayLike, b: ArrayLike) -> float:
    """Rotation angle (rad, in [0, π]) taking orientation b to orientation a."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    c = abs(float(a @ b)) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(2.0 * np.arccos(min(c, 1.0)))
