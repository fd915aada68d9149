"""End-effector repulsion: a bounded repulsive velocity (Flacco et al. 2012),
eqs. (3.47)-(3.50). It enters the position loop through (3.51), in
:func:`hri_tools.control.tasks.position.position_velocity`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@njit(cache=True)
def v_mag(d: float, v_max: float, rho: float, b: float) -> float:
    """v_mag(d) = v_max / (1 + exp((2d/ρ − 1) b)) for d ≤ ρ, 0 beyond, eq. (3.48).

    [resolved] The printed exponent is garbled; this is Flacco et al.'s form:
    v_mag(0) = v_max/(1 + e^{−b}) ≈ v_max, v_mag(ρ) = v_max/(1 + e^{b}) ≈ 0.
    """
    if d > rho:
        return 0.0
    x = (2.0 * d / rho - 1.0) * b
    return 0.0 if x > 700.0 else v_max / (1.0 + math.exp(x))


def repulsion_magnitude(d: ArrayLike, v_max: float, rho: float, b: float) -> Array:
    """:func:`v_mag` (3.48) element-wise, for an array of distances."""
    d = np.asarray(d, dtype=float)
    out = np.array([v_mag(float(x), float(v_max), float(rho), float(b)) for x in d.reshape(-1)])
    return out.reshape(d.shape)


@njit(cache=True)
def _ee_kernel(p_e: np.ndarray, pts: np.ndarray, v_max: float, rho: float,
               b: float) -> tuple[np.ndarray, np.ndarray, float, int, int, int]:
    """f_r (3.50) and f_t = Σ_k v_mag(d_k) η_k/d_k over points within ρ (3.47),
    (3.49); the nearest point's distance and index; the number of points
    within ρ and of non-finite points. ``pts`` is (3, N)."""
    f_t = np.zeros(3)
    d_min = np.inf
    i_min = -1
    n_in = 0
    n_bad = 0
    for k in range(pts.shape[1]):
        e0 = p_e[0] - pts[0, k]
        e1 = p_e[1] - pts[1, k]
        e2 = p_e[2] - pts[2, k]
        d = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        if not math.isfinite(d):
            n_bad += 1
            continue
        if d < d_min:
            d_min = d
            i_min = k
        if d <= rho:
            n_in += 1
            if d > 0.0:
                m = v_mag(d, v_max, rho, b) / d
                f_t[0] += m * e0
                f_t[1] += m * e1
                f_t[2] += m * e2
    f_r = np.zeros(3)
    norm = math.sqrt(f_t[0] * f_t[0] + f_t[1] * f_t[1] + f_t[2] * f_t[2])
    if n_in > 0 and norm > 0.0:
        g = v_mag(d_min, v_max, rho, b) / norm
        f_r[0] = g * f_t[0]
        f_r[1] = g * f_t[1]
        f_r[2] = g * f_t[2]
    return f_r, f_t, d_min, i_min, n_in, n_bad


@dataclass(frozen=True)
class EERepulsion:
    """Result of :func:`ee_repulsion`: the repulsive velocity f_r (3.50), the sum
    f_t (3.49), the nearest point's distance d_min (inf without points) and
    index (−1), the number of points within ρ and of non-finite points (skipped)."""

    f_r: Array
    f_t: Array
    d_min: float
    nearest: int
    n_within: int
    n_invalid: int


def ee_repulsion_t(p_e: Array, points_t: Array, v_max: float, rho: float,
                   b: float) -> EERepulsion:
    """:func:`ee_repulsion` for points given as a C-contiguous (3, N) array."""
    f_r, f_t, d_min, i_min, n_in, n_bad = _ee_kernel(p_e, points_t, float(v_max), float(rho),
                                                     float(b))
    return EERepulsion(f_r, f_t, float(d_min), int(i_min), int(n_in), int(n_bad))


def ee_repulsion(p_e: ArrayLike, points: ArrayLike, v_max: float, rho: float,
                 b: float) -> EERepulsion:
    """f_r = v_mag(d_min) f_t/‖f_t‖, eq. (3.50), with f_t = Σ_k f_EO,k (3.49) and
    f_EO = v_mag(d) η_EO/d (3.47), η_EO = p_e − p_o, for points (N, 3).

    Only points within ρ contribute. A point exactly at p_e has no direction
    and adds nothing to f_t; if f_t is zero (no point within ρ, or directions
    that cancel) f_r = 0.
    """
    p = np.ascontiguousarray(np.asarray(p_e, dtype=float).reshape(3))
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    return ee_repulsion_t(p, np.ascontiguousarray(P.T), v_max, rho, b)
