"""What every solver returns: the estimate T_bc, residuals (4.6), covariance, status."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hri_tools.geometry.transforms import homogeneous, matrix_to_euler_zyx

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Solution:
    """An estimate of the RGB camera pose (R_bc, p_bc) with its diagnostics.

    ``residuals`` (N, 3) are f_i = p_b,i − p_bc − R_bc p_c,i (m), eq. (4.6), for
    every observation; ``inliers`` marks those the solver kept. ``covariance``
    (6, 6) is over (δp_bc [m], δθ [rad]) with R = exp(Q(δθ)) R̂_bc (base-frame
    rotation perturbation); None when it cannot be computed. ``history`` holds
    the Newton iterates x_bc(k) = [p_bc; φ_bc] (K+1, 6).
    """

    solver: str
    R: Array
    p: Array
    residuals: Array
    inliers: NDArray[np.bool_]
    covariance: Array | None
    converged: bool
    iterations: int
    message: str = ""
    history: Array | None = field(default=None, compare=False)
    weights: Array | None = field(default=None, compare=False)

    @property
    def T(self) -> Array:
        """T_bc as a 4×4 homogeneous transform."""
        return homogeneous(self.R, self.p)

    @property
    def euler_zyx(self) -> Array:
        """φ_bc = (φ_z, φ_y, φ_x) of R_bc (rad)."""
        return matrix_to_euler_zyx(self.R)

    @property
    def finite(self) -> bool:
        """True when R and p are finite numbers."""
        return bool(np.all(np.isfinite(self.R)) and np.all(np.isfinite(self.p)))

    @property
    def rms_mm(self) -> float:
        """RMS residual norm over the inliers (mm)."""
        r = self.residuals[self.inliers]
        if len(r) == 0 or not np.all(np.isfinite(r)):
            return float("nan")
        return float(1000.0 * np.sqrt(np.mean(np.sum(r**2, axis=1))))


def residuals(R: Array, p: Array, p_base: Array, p_cam: Array) -> Array:
    """f_i = p_b,i − p_bc − R_bc p_c,i, eq. (4.6), as an (N, 3) array."""
    return p_base - p - p_cam @ R.T
