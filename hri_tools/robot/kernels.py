"""Compiled inner loops of forward kinematics and the geometric Jacobian.

Plain loops over small arrays, compiled by numba (``cache=True``). They are the
only place these products are written; :mod:`hri_tools.robot.chain` wraps them.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def mul_rigid(A: np.ndarray, B: np.ndarray, out: np.ndarray) -> None:
    """out = A B for rigid 4×4 transforms (last row 0 0 0 1), without BLAS."""
    for r in range(3):
        a0, a1, a2 = A[r, 0], A[r, 1], A[r, 2]
        for c in range(4):
            out[r, c] = a0 * B[0, c] + a1 * B[1, c] + a2 * B[2, c]
        out[r, 3] += A[r, 3]
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(cache=True, inline="always")
def joint_motion(x: float, y: float, z: float, prismatic: bool, v: float,
                 M: np.ndarray) -> None:
    """M = the motion of a joint about (revolute, Rodrigues) or along (prismatic)
    the unit axis (x, y, z) by ``v``."""
    for r in range(4):
        for c in range(4):
            M[r, c] = 1.0 if r == c else 0.0
    if prismatic:
        M[0, 3] = x * v
        M[1, 3] = y * v
        M[2, 3] = z * v
        return
    c = np.cos(v)
    s = np.sin(v)
    w = 1.0 - c
    M[0, 0] = c + x * x * w
    M[0, 1] = x * y * w - z * s
    M[0, 2] = x * z * w + y * s
    M[1, 0] = y * x * w + z * s
    M[1, 1] = c + y * y * w
    M[1, 2] = y * z * w - x * s
    M[2, 0] = z * x * w - y * s
    M[2, 1] = z * y * w + x * s
    M[2, 2] = c + z * z * w


@njit(cache=True)
def chain_frames(fixed: np.ndarray, axes: np.ndarray, prismatic: np.ndarray,
                 q: np.ndarray) -> np.ndarray:
    """Child frames of each movable joint, (2.9)-(2.11): T_i = T_{i−1} F_i M_i(q_i).

    ``fixed[i]`` (4×4) takes the previous movable joint's child frame (or the
    chain base) to joint i's origin, fixed joints folded in; ``axes[i]`` is the
    unit axis in that frame; M_i rotates about it (Rodrigues) or, for a
    prismatic joint, translates along it. Returns (n, 4, 4); a non-finite joint
    value raises ValueError.
    """
    n = q.shape[0]
    out = np.empty((n, 4, 4))
    T = np.eye(4)
    A = np.empty((4, 4))
    M = np.empty((4, 4))
    for i in range(n):
        if not np.isfinite(q[i]):
            raise ValueError("joint values must be finite")
        mul_rigid(T, fixed[i], A)
        joint_motion(axes[i, 0], axes[i, 1], axes[i, 2], prismatic[i], q[i], M)
        mul_rigid(A, M, out[i])
        T = out[i]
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
        a0, a1, a2 = axes[i, 0], axes[i, 1], axes[i, 2]
        h = np.empty(3)
        for r in range(3):
            h[r] = frames[i, r, 0] * a0 + frames[i, r, 1] * a1 + frames[i, r, 2] * a2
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


@njit(cache=True)
def tip_pose_jacobian(fixed: np.ndarray, axes: np.ndarray, prismatic: np.ndarray,
                      q: np.ndarray, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip pose T = T_n · offset (2.9) and its Jacobian (2.27) in one pass."""
    frames = chain_frames(fixed, axes, prismatic, q)
    T = np.empty((4, 4))
    mul_rigid(frames[frames.shape[0] - 1], offset, T)
    p = np.empty(3)
    p[0] = T[0, 3]
    p[1] = T[1, 3]
    p[2] = T[2, 3]
    return T, point_jacobian(frames, axes, prismatic, frames.shape[0], p)


@njit(cache=True)
def tree_poses(parent: np.ndarray, child: np.ndarray, origin: np.ndarray, axes: np.ndarray,
               kind: np.ndarray, qi: np.ndarray, q: np.ndarray, n_links: int) -> np.ndarray:
    """Every link pose of a tree, (2.9)-(2.11): joints in topological order, link 0
    the root; ``kind`` 0 fixed, 1 revolute, 2 prismatic; ``qi`` the joint's
    position in ``q``. Returns (n_links, 4, 4)."""
    out = np.empty((n_links, 4, 4))
    for r in range(4):
        for c in range(4):
            out[0, r, c] = 1.0 if r == c else 0.0
    A = np.empty((4, 4))
    M = np.empty((4, 4))
    for j in range(parent.shape[0]):
        mul_rigid(out[parent[j]], origin[j], A)
        if kind[j] == 0:
            out[child[j]] = A
            continue
        v = q[qi[j]]
        if not np.isfinite(v):
            raise ValueError("joint values must be finite")
        joint_motion(axes[j, 0], axes[j, 1], axes[j, 2], kind[j] == 2, v, M)
        mul_rigid(A, M, out[child[j]])
    return out
