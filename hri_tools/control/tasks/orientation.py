"""Orientation loop with unit quaternions, eqs. (3.16)-(3.18)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.control.tasks.position import gain_matrix, task_velocity
from hri_tools.geometry.quaternion import orientation_error

Array = NDArray[np.float64]

__all__ = ["orientation_error", "orientation_velocity"]


def orientation_velocity(e_o: ArrayLike, w_d: ArrayLike | None, k_o: float | ArrayLike) -> Array:
    """v_o = ω_d + K_o e_o, eq. (3.18), by
    :func:`~hri_tools.control.tasks.position.task_velocity`; e_o = e_qv the vector
    part of q_d * q⁻¹ (3.16)-(3.17), from
    :func:`hri_tools.geometry.quaternion.orientation_error`.

    ``k_o`` is a scalar (K_o = k_o I) or a 3×3 symmetric positive definite matrix.
    """
    out = np.empty(3)
    w = np.zeros(3) if w_d is None else np.ascontiguousarray(w_d, dtype=float).reshape(3)
    task_velocity(np.ascontiguousarray(e_o, dtype=float).reshape(3), gain_matrix(k_o), w,
                  np.zeros(3), out)
    return out
