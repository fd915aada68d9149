"""Orientation loop with unit quaternions, eqs. (3.16)-(3.18)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.quaternion import orientation_error

Array = NDArray[np.float64]

__all__ = ["orientation_error", "orientation_velocity"]


def orientation_velocity(e_o: ArrayLike, w_d: ArrayLike | None, k_o: float | ArrayLike) -> Array:
    """v_o = ω_d + K_o e_o, eq. (3.18), e_o = e_qv the vector part of q_d * q⁻¹
    (3.16)-(3.17), from :func:`hri_tools.geometry.quaternion.orientation_error`.

    ``k_o`` is a scalar (K_o = k_o I) or a 3×3 symmetric positive definite matrix.
    """
    e = np.asarray(e_o, dtype=float)
    K = np.asarray(k_o, dtype=float)
    v = K @ e if K.ndim == 2 else K * e
    return v if w_d is None else v + np.asarray(w_d, dtype=float)
