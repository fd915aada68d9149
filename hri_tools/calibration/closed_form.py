"""Closed-form rigid registration by SVD (Kabsch 1976; Umeyama 1991 without scale).

Minimises Σ w_i ‖p_b,i − p_bc − R_bc p_c,i‖², the objective of (4.6), globally:
no starting guess, no iterations.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.calibration.conditioning import check_points
from hri_tools.calibration.covariance import pose_covariance
from hri_tools.calibration.observations import Observations
from hri_tools.calibration.solution import Solution, residuals

Array = NDArray[np.float64]


def kabsch(p_base: ArrayLike, p_cam: ArrayLike, weights: ArrayLike | None = None
           ) -> tuple[Array, Array]:
    """(R_bc, p_bc) minimising Σ w_i ‖p_b,i − p_bc − R_bc p_c,i‖².

    With weighted centroids b̄, c̄ and H = Σ w_i (p_c,i − c̄)(p_b,i − b̄)ᵀ = U S Vᵀ:
    R = V diag(1, 1, det(V Uᵀ)) Uᵀ, p = b̄ − R c̄ (the reflection is excluded).
    """
    B = np.asarray(p_base, dtype=float)
    C = np.asarray(p_cam, dtype=float)
    w = np.ones(len(B)) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    b = w @ B
    c = w @ C
    H = (C - c).T @ ((B - b) * w[:, None])
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return R, b - R @ c


def scalar_weights(obs: Observations) -> Array:
    """w_i = 3 / trace(Σ_i): inverse mean variance per point (1 without covariances)."""
    if obs.cov_cam is None:
        return np.ones(len(obs))
    return 3.0 / np.trace(obs.cov_cam, axis1=1, axis2=2)


def solve_closed_form(obs: Observations, *, weighted: bool = False,
                      check: bool = True) -> Solution:
    """Closed-form estimate of T_bc with residuals (4.6) and an a-posteriori
    covariance (isotropic, or with Σ_i if ``weighted``)."""
    if check:
        check_points(obs.p_base, obs.source)
    w = scalar_weights(obs) if weighted else None
    R, p = kabsch(obs.p_base, obs.p_cam, w)
    res = residuals(R, p, obs.p_base, obs.p_cam)
    cov = pose_covariance(R, p, obs.p_base, obs.p_cam, obs.cov_cam if weighted else None)
    return Solution("closed-form", R, p, res, np.ones(len(obs), dtype=bool), cov, True, 0,
                    "SVD", weights=w)
