"""Unit quaternions q = (q_s, q_v), scalar first, as in Appendix B.

Arrays have shape (4,): ``[q_s, q_vx, q_vy, q_vz]``. The product is Hamilton's
(B.8), so that ``to_matrix(product(a, b)) == to_matrix(a) @ to_matrix(b)``.
"""

from __future__ import annotations

import math
from typing import Any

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


# Shepperd's method: s = 4 q_k for the component k with the largest 4 q_k² (from a square
# root), the others from the off-diagonal terms. Row k: where (q_s, q_x, q_y, q_z) are in
# (s/4, (r32−r23)/s, (r13−r31)/s, (r21−r12)/s, (r12+r21)/s, (r13+r31)/s, (r23+r32)/s).
_PARTS = ((0, 1, 2, 3), (1, 0, 4, 5), (2, 4, 0, 6), (3, 5, 6, 0))


def _radicand(k: int, r11: Any, r22: Any, r33: Any, t: Any) -> Any:
    """4 q_k² of component k (0 = s, 1..3 = x, y, z), eqs. (B.5)-(B.6) before the root."""
    if k == 0:
        return 1.0 + t
    if k == 1:
        return 1.0 + r11 - r22 - r33
    if k == 2:
        return 1.0 + r22 - r11 - r33
    return 1.0 + r33 - r11 - r22


def from_matrix(R: ArrayLike) -> Array:
    """Quaternion of a rotation matrix with q_s ≥ 0, eqs. (B.5)-(B.6).

    (B.5)-(B.6) take square roots of the diagonal combinations, which loses half
    the digits where a combination is near zero. The same quaternion (same signs,
    q_s ≥ 0) is computed here by Shepperd's method: the largest of the four
    combinations sets one component by a square root and the others follow from
    the off-diagonal terms, so every component keeps full precision. One matrix in
    scalar arithmetic (a control cycle's cost); :func:`from_matrices` does the same
    operations on a stack, bit for bit (tested on every branch).
    """
    R = np.asarray(R, dtype=float)
    (r11, r12, r13), (r21, r22, r23), (r31, r32, r33) = R[:3, :3].tolist()
    t = r11 + r22 + r33
    k, big = 0, t  # the first strictly largest 4 q_k² − 1 (NaN never wins)
    for i, c in enumerate((2 * r11 - t, 2 * r22 - t, 2 * r33 - t), 1):
        if c > big:
            k, big = i, c
    s = 2.0 * math.sqrt(max(_radicand(k, r11, r22, r33, t), 0.0))
    v = (s / 4.0, (r32 - r23) / s, (r13 - r31) / s, (r21 - r12) / s, (r12 + r21) / s,
         (r13 + r31) / s, (r23 + r32) / s)
    q = [v[i] for i in _PARTS[k]]
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if q[0] < 0.0:
        n = -n
    return np.array([q[0] / n, q[1] / n, q[2] / n, q[3] / n])


def from_matrices(R: ArrayLike) -> Array:
    """Quaternions (..., 4), q_s ≥ 0, of rotation matrices (..., 3, 3), eqs. (B.5)-(B.6)
    by Shepperd's method: :func:`from_matrix`'s operations in the same order on whole
    arrays (same branch choice), so row for row bit for bit its result."""
    R = np.asarray(R, dtype=float)
    shape = R.shape[:-2]
    F = R.reshape(-1, *R.shape[-2:])
    (r11, r12, r13), (r21, r22, r23), (r31, r32, r33) = (
        [F[:, i, j] for j in range(3)] for i in range(3))
    m = len(F)
    t = r11 + r22 + r33
    C = np.empty((4, m))  # 4 q_k² − 1, k = s, x, y, z
    C[0] = t
    for i, r in enumerate((r11, r22, r33), 1):
        C[i] = 2 * r - t
    # from_matrix's choice, the first strictly largest: argmax takes the first maximum; a
    # NaN combination never wins, a NaN t always does (every combination is NaN then).
    nan = np.isnan(C)
    C[nan] = -np.inf
    C[0, nan[0]] = np.inf
    k = np.argmax(C, axis=0)
    rows = np.arange(m)
    rad = np.empty((4, m))
    for b in range(4):
        rad[b] = _radicand(b, r11, r22, r33, t)
    with np.errstate(invalid="ignore"):
        s = 2.0 * np.sqrt(np.maximum(rad[k, rows], 0.0))
    v = np.empty((m, 7))
    v[:, 0] = s / 4.0
    for i, (a, sign, b) in enumerate(((r32, -1, r23), (r13, -1, r31), (r21, -1, r12),
                                      (r12, 1, r21), (r13, 1, r31), (r23, 1, r32)), 1):
        v[:, i] = ((a - b) if sign < 0 else (a + b)) / s
    q = v[rows[:, None], np.asarray(_PARTS)[k]]
    q0, q1, q2, q3 = q.T
    n = np.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    q /= np.where(q0 < 0.0, -n, n)[:, None]
    return q.reshape(*shape, 4)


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
