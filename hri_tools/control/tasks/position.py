"""Position loop, eqs. (3.12)-(3.14) and (3.51)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def position_error(p_d: ArrayLike, p: ArrayLike) -> Array:
    """e_p = p_d − p, eq. (3.12)."""
    return np.asarray(p_d, dtype=float) - np.asarray(p, dtype=float)


def gain_matrix(k: float | ArrayLike) -> Array:
    """A gain as a 3×3 matrix: a scalar k becomes k I (K_p = k_p I, K_o = k_o I)."""
    K = np.asarray(k, dtype=float)
    if K.ndim == 0:
        return float(K) * np.eye(3)
    if K.shape != (3, 3):
        raise ValueError(f"a gain must be a scalar or 3×3, got shape {K.shape}")
    return np.ascontiguousarray(K)


@njit(cache=True)
def task_velocity(e: np.ndarray, K: np.ndarray, feed_forward: np.ndarray,
                  extra: np.ndarray, out: np.ndarray) -> None:
    """out = K e + feed_forward + extra, for 3-vectors and a 3×3 gain: the
    position law v_p = K_p e_p + ṗ_d (3.14), with the EE repulsion v_p,r =
    K_p e_p + ṗ_d + f_r (3.51), and the orientation law v_o = K_o e_o + ω_d
    (3.18) with extra = 0. (A scalar gain k is K = k I: k e_i + 0 + 0 = k e_i
    exactly.)"""
    for r in range(3):
        out[r] = ((K[r, 0] * e[0] + K[r, 1] * e[1] + K[r, 2] * e[2]) + feed_forward[r]) + extra[r]


def position_velocity(e_p: ArrayLike, pd_dot: ArrayLike, k_p: float | ArrayLike,
                      f_r: ArrayLike | None = None) -> Array:
    """v_p = K_p e_p + ṗ_d, eq. (3.14); with the EE repulsion f_r,
    v_p,r = K_p e_p + ṗ_d + f_r, eq. (3.51), by :func:`task_velocity`.

    ``k_p`` is a scalar (K_p = k_p I) or a 3×3 symmetric positive definite matrix.
    """
    out = np.empty(3)
    extra = np.zeros(3) if f_r is None else np.ascontiguousarray(f_r, dtype=float).reshape(3)
    task_velocity(np.ascontiguousarray(e_p, dtype=float).reshape(3), gain_matrix(k_p),
                  np.ascontiguousarray(pd_dot, dtype=float).reshape(3), extra, out)
    return out
