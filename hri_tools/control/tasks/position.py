"""Position loop, eqs. (3.12)-(3.14) and (3.51)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def position_error(p_d: ArrayLike, p: ArrayLike) -> Array:
    """e_p = p_d − p, eq. (3.12)."""
    return np.asarray(p_d, dtype=float) - np.asarray(p, dtype=float)


def position_velocity(e_p: ArrayLike, pd_dot: ArrayLike, k_p: float | ArrayLike,
                      f_r: ArrayLike | None = None) -> Array:
    """v_p = K_p e_p + ṗ_d, eq. (3.14); with the EE repulsion f_r,
    v_p,r = K_p e_p + ṗ_d + f_r, eq. (3.51).

    ``k_p`` is a scalar (K_p = k_p I) or a 3×3 symmetric positive definite matrix.
    """
    e = np.asarray(e_p, dtype=float)
    K = np.asarray(k_p, dtype=float)
    v = (K @ e if K.ndim == 2 else K * e) + np.asarray(pd_dot, dtype=float)
    return v if f_r is None else v + np.asarray(f_r, dtype=float)
