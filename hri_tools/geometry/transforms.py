"""Rotations and homogeneous transforms (ch. 2 of the dissertation)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def skew(v: ArrayLike) -> Array:
    """Cross-product matrix Q(v), so that Q(v) w = v × w (Appendix B)."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rot_x(a: float) -> Array:
    """Elementary rotation about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> Array:
    """Elementary rotation about y."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> Array:
    """Elementary rotation about z."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_matrix(rpy: ArrayLike) -> Array:
    """URDF roll-pitch-yaw (fixed axes x, y, z): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = np.asarray(rpy, dtype=float)
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def euler_zyx_to_matrix(phi: ArrayLike) -> Array:
    """Euler ZYX angles φ = (φ_z, φ_y, φ_x) to R = Rz(φ_z) Ry(φ_y) Rx(φ_x), as in (4.2)."""
    z, y, x = np.asarray(phi, dtype=float)
    return rot_z(z) @ rot_y(y) @ rot_x(x)


def matrix_to_euler_zyx(R: ArrayLike) -> Array:
    """Inverse of :func:`euler_zyx_to_matrix` (φ_y in [−π/2, π/2])."""
    R = np.asarray(R, dtype=float)
    y = np.arcsin(np.clip(-R[2, 0], -1.0, 1.0))
    z = np.arctan2(R[1, 0], R[0, 0])
    x = np.arctan2(R[2, 1], R[2, 2])
    return np.array([z, y, x])


def axis_angle_to_matrix(axis: ArrayLike, angle: float) -> Array:
    """Rodrigues' formula for a unit axis."""
    k = np.asarray(axis, dtype=float)
    K = skew(k)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def homogeneous(R: ArrayLike | None = None, p: ArrayLike | None = None) -> Array:
    """4×4 homogeneous transform from a rotation and a translation (2.9)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def invert(T: ArrayLike) -> Array:
    """Inverse of a rigid transform without a general matrix inverse."""
    T = np.asarray(T, dtype=float)
    R, p = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ p
    return out


def transform_points(T: ArrayLike, points: ArrayLike) -> Array:
    """Apply a 4×4 transform to an (N, 3) array of points."""
    T = np.asarray(T, dtype=float)
    P = np.asarray(points, dtype=float)
    return P @ T[:3, :3].T + T[:3, 3]
