"""Distance from points to a segment, eqs. (3.44)-(3.46)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def segment_parameter(p1: ArrayLike, p2: ArrayLike, points: ArrayLike) -> Array:
    """λ = −(p_1 − p_o)·(p_2 − p_1)/‖p_2 − p_1‖², eq. (3.44), unclamped, per point.

    ``points`` has shape (N, 3) or (3,). A zero-length segment gives λ = 0.
    """
    p1 = np.asarray(p1, dtype=float)
    d = np.asarray(p2, dtype=float) - p1
    P = np.asarray(points, dtype=float)
    dd = float(d @ d)
    if dd == 0.0:
        return np.zeros(P.shape[:-1])
    return ((P - p1) @ d) / dd


def closest_point_on_segment(
    p1: ArrayLike, p2: ArrayLike, points: ArrayLike
) -> tuple[Array, Array]:
    """Closest points p_l on the segment and distances η, eqs. (3.44)-(3.46).

    λ is clamped to [0, 1]; η = ‖p_o − (p_1 + λ (p_2 − p_1))‖.
    Returns (closest points with the shape of ``points``, distances).
    """
    p1 = np.asarray(p1, dtype=float)
    d = np.asarray(p2, dtype=float) - p1
    P = np.asarray(points, dtype=float)
    lam = np.clip(segment_parameter(p1, p1 + d, P), 0.0, 1.0)
    closest = p1 + lam[..., None] * d
    return closest, np.linalg.norm(P - closest, axis=-1)
