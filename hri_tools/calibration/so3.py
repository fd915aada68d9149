"""Rotation vectors on SO(3): exp, log and geodesic distance (for LM and covariances)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.transforms import skew

Array = NDArray[np.float64]


def exp(w: ArrayLike) -> Array:
    """R = exp(Q(w)) by Rodrigues' formula (w: rotation vector, rad)."""
    w = np.asarray(w, dtype=float)
    th = float(np.linalg.norm(w))
    K = skew(w)
    if th < 1e-8:
        return np.eye(3) + K + 0.5 * (K @ K)
    return np.eye(3) + (np.sin(th) / th) * K + ((1.0 - np.cos(th)) / th**2) * (K @ K)


def log(R: ArrayLike) -> Array:
    """Rotation vector w with exp(Q(w)) = R, |w| in [0, π]."""
    R = np.asarray(R, dtype=float)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    th = float(np.arctan2(0.5 * np.linalg.norm(v), 0.5 * (np.trace(R) - 1.0)))
    if th < 1e-6:
        return 0.5 * v
    if np.pi - th < 1e-4:
        # near π: axis from the symmetric part, sign from the skew part
        B = (R + np.eye(3)) / 2.0
        k = int(np.argmax(np.diag(B)))
        axis = B[:, k] / np.sqrt(max(B[k, k], 1e-300))
        if np.dot(axis, v) < 0:
            axis = -axis
        return th * axis / np.linalg.norm(axis)
    return (th / (2.0 * np.sin(th))) * v


def angle(R_a: ArrayLike, R_b: ArrayLike) -> float:
    """Geodesic distance ‖log(R_a R_bᵀ)‖ between two rotations (rad)."""
    Ra = np.asarray(R_a, dtype=float)
    Rb = np.asarray(R_b, dtype=float)
    return float(np.linalg.norm(log(Ra @ Rb.T)))


def is_rotation(R: ArrayLike, tol: float = 1e-6) -> bool:
    """True when R is orthonormal with determinant +1 (within ``tol``)."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        return False
    return bool(np.allclose(R.T @ R, np.eye(3), atol=tol) and abs(np.linalg.det(R) - 1.0) < tol)
