"""Compiled twins of the two quaternion functions a control cycle needs, for the
fused cycle (:mod:`hri_tools.control.fused`): the same operations in the same
order as :func:`hri_tools.geometry.quaternion.from_matrix` and
:func:`hri_tools.geometry.quaternion.orientation_error` (a test checks that they
agree to the last bit), written into caller-provided arrays."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def quat_from_rotation(R: np.ndarray, out: np.ndarray) -> None:
    """Quaternion (scalar first, q_s ≥ 0) of the rotation part of ``R`` (3×3 or
    4×4), eqs. (B.5)-(B.6) by Shepperd's method, into ``out`` (4)."""
    r11, r12, r13 = R[0, 0], R[0, 1], R[0, 2]
    r21, r22, r23 = R[1, 0], R[1, 1], R[1, 2]
    r31, r32, r33 = R[2, 0], R[2, 1], R[2, 2]
    t = r11 + r22 + r33
    # 4 q_i² − 1 for i = s, x, y, z: (B.5)-(B.6) before the square root
    k, big = 0, t
    c = 2 * r11 - t
    if c > big:
        k, big = 1, c
    c = 2 * r22 - t
    if c > big:
        k, big = 2, c
    c = 2 * r33 - t
    if c > big:
        k, big = 3, c
    if k == 0:
        s = 2.0 * math.sqrt(max(1.0 + t, 0.0))
        q0, q1, q2, q3 = s / 4.0, (r32 - r23) / s, (r13 - r31) / s, (r21 - r12) / s
    elif k == 1:
        s = 2.0 * math.sqrt(max(1.0 + r11 - r22 - r33, 0.0))
        q0, q1, q2, q3 = (r32 - r23) / s, s / 4.0, (r12 + r21) / s, (r13 + r31) / s
    elif k == 2:
        s = 2.0 * math.sqrt(max(1.0 + r22 - r11 - r33, 0.0))
        q0, q1, q2, q3 = (r13 - r31) / s, (r12 + r21) / s, s / 4.0, (r23 + r32) / s
    else:
        s = 2.0 * math.sqrt(max(1.0 + r33 - r11 - r22, 0.0))
        q0, q1, q2, q3 = (r21 - r12) / s, (r13 + r31) / s, (r23 + r32) / s, s / 4.0
    n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    if q0 < 0.0:
        n = -n
    out[0] = q0 / n
    out[1] = q1 / n
    out[2] = q2 / n
    out[3] = q3 / n


@njit(cache=True)
def quat_orientation_error(q_d: np.ndarray, q: np.ndarray, out: np.ndarray) -> None:
    """e_o = e_qv = q_s q_vd − q_sd q_v − Q(q_vd) q_v, eq. (3.17), the vector part
    of q_d * q⁻¹, into ``out`` (3); the sign taken so that e_qs ≥ 0 [resolved]."""
    sd, xd, yd, zd = q_d[0], q_d[1], q_d[2], q_d[3]
    s, x, y, z = q[0], q[1], q[2], q[3]
    e_qs = sd * s + xd * x + yd * y + zd * z
    ex = s * xd - sd * x - (yd * z - zd * y)
    ey = s * yd - sd * y - (zd * x - xd * z)
    ez = s * zd - sd * z - (xd * y - yd * x)
    if e_qs < 0.0:
        ex, ey, ez = -ex, -ey, -ez
    out[0] = ex
    out[1] = ey
    out[2] = ez
