"""Compiled inner loops of forward kinematics and the geometric Jacobian.

Plain loops over small arrays, compiled by numba (``cache=True``). They are the
only place these products are written; :mod:`hri_tools.robot.chain` wraps them.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def chain_frames(fixed: np.ndarray, axes: np.ndarray, prismatic: np.ndarray,
                 q: np.ndarray) -> np.ndarray:
    """Child frames of each movable joint, (2.9)-(2.11): T_i = T_{i−1} F_i M_i(q_i).

    ``fixed[i]`` (4×4) takes the previous movable joint's child frame (or the
    chain base) to joint i's origin, fixed joints folded in; ``axes[i]`` is the
    unit axis in that frame; M_i rotates about it (Rodrigues) or, for a
    prismatic joint, translates along it. Returns (n, 4, 4).
    """
    n = q.shape[0]
    out = np.empty((n, 4, 4))
    T = np.eye(4)
    M = np.eye(4)
    for i in range(n):
        T = T @ fixed[i]
        x, y, z = axes[i, 0], axes[i, 1], axes[i, 2]
        for r in range(4):
            for c in range(4):
                M[r, c] = 1.0 if r == c else 0.0
        if prismatic[i]:
            M[0, 3] = x * q[i]
            M[1, 3] = y * q[i]
            M[2, 3] = z * q[i]
        else:
            c = np.cos(q[i])
            s = np.sin(q[i])
            v = 1.0 - c
            M[0, 0] = c + x * x * v
            M[0, 1] = x * y * v - z * s
            M[0, 2] = x * z * v + y * s
            M[1, 0] = y * x * v + z * s
            M[1, 1] = c + y * y * v
            M[1, 2] = y * z * v - x * s
            M[2, 0] = z * x * v - y * s
            M[2, 1] = z * y * v + x * s
            M[2, 2] = c + z * z * v
        T = T @ M
        out[i] = T
    return out


@njit(cache=True)
def point_jacobian(frames: np.ndarray, axes: np.ndarray, prismatic: np.ndarray,
                   n_active: int, p: np.ndarray) -> np.ndarray:
    """Geometric Jacobian of base-frame point ``p``, eq. (2.27).

    Column i (i < ``n_active``) is ``[h_i × (p − p_i); h_i]`` for a revolute
    joint and ``[h_i; 0]`` for a prismatic one, h_i the axis and p_i the origin
    of joint i in the base frame; columns of joints after the point's link are 0.
    """
    n = frames.shape[0]
    J = np.zeros((6, n))
    for i in range(n_active):
        R = frames[i, :3, :3]
        h = R @ axes[i]
        if prismatic[i]:
            J[0, i] = h[0]
            J[1, i] = h[1]
            J[2, i] = h[2]
        else:
            d0 = p[0] - frames[i, 0, 3]
            d1 = p[1] - frames[i, 1, 3]
            d2 = p[2] - frames[i, 2, 3]
            J[0, i] = h[1] * d2 - h[2] * d1
            J[1, i] = h[2] * d0 - h[0] * d2
            J[2, i] = h[0] * d1 - h[1] * d0
            J[3, i] = h[0]
            J[4, i] = h[1]
            J[5, i] = h[2]
    return J
