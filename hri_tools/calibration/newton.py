"""The dissertation's solver: Newton (Gauss-Newton) on Euler ZYX angles, (4.6)-(4.9).

x_bc = [p_bc; φ_bc], φ_bc = (ζ, ι, ψ) with R_bc = Rz(ζ) Ry(ι) Rx(ψ). A fixed
number of iterations x(k+1) = x(k) − β J_f† f from a given start, J_f† the left
pseudo-inverse (J_fᵀ J_f)⁻¹ J_fᵀ. No global convergence guarantee (§4.1).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.calibration.conditioning import check_points
from hri_tools.calibration.covariance import pose_covariance
from hri_tools.calibration.observations import Observations
from hri_tools.calibration.solution import Solution, residuals
from hri_tools.geometry.transforms import euler_zyx_to_matrix, rot_x, rot_y, rot_z, skew

Array = NDArray[np.float64]

_EX, _EY, _EZ = skew([1.0, 0.0, 0.0]), skew([0.0, 1.0, 0.0]), skew([0.0, 0.0, 1.0])


def objective(x: ArrayLike, p_base: Array, p_cam: Array) -> Array:
    """f(p_bc, R_bc) ∈ R^{3N}, eq. (4.6): stacked p_b,i − p_bc − R_bc p_c,i."""
    x = np.asarray(x, dtype=float)
    return residuals(euler_zyx_to_matrix(x[3:]), x[:3], p_base, p_cam).reshape(-1)


def jacobian(x: ArrayLike, p_cam: Array) -> Array:
    """J_f (3N, 6), eqs. (4.7)-(4.8): ∂f/∂p_bc = −[I … I]ᵀ and
    ∂f/∂φ_bc = −[∂R/∂ζ p_c,i, ∂R/∂ι p_c,i, ∂R/∂ψ p_c,i] row-block i."""
    x = np.asarray(x, dtype=float)
    z, y, xr = x[3:]
    Rz, Ry, Rx = rot_z(z), rot_y(y), rot_x(xr)
    dR = (_EZ @ Rz @ Ry @ Rx, Rz @ _EY @ Ry @ Rx, Rz @ Ry @ _EX @ Rx)
    n = len(p_cam)
    J = np.empty((n, 3, 6))
    J[:, :, :3] = -np.eye(3)
    for k, D in enumerate(dR):
        J[:, :, 3 + k] = -(p_cam @ D.T)
    return J.reshape(3 * n, 6)


def newton_step(x: Array, p_base: Array, p_cam: Array, beta: float) -> Array:
    """One iteration of (4.9): x − β (J_fᵀ J_f)⁻¹ J_fᵀ f. Raises LinAlgError if singular."""
    J = jacobian(x, p_cam)
    f = objective(x, p_base, p_cam)
    return x - beta * np.linalg.solve(J.T @ J, J.T @ f)


def solve_newton(obs: Observations, x0: ArrayLike, *, beta: float = 1.0, iterations: int = 50,
                 tol: float = 1e-9, check: bool = True) -> Solution:
    """Run (4.9) for exactly ``iterations`` steps from ``x0`` = [p_bc; φ_bc] (m, rad).

    ``converged`` is True when the last step moved x by less than ``tol`` (max
    norm) and the iterate is finite; a singular J_fᵀJ_f or a non-finite iterate
    stops early, not converged. The history of iterates is kept.
    """
    if check:
        check_points(obs.p_base, obs.source)
    if beta <= 0:
        raise ValueError("beta must be positive")
    x = np.asarray(x0, dtype=float).reshape(-1)
    if x.shape != (6,) or not np.all(np.isfinite(x)):
        raise ValueError("x0 must be 6 finite numbers [p_bc; φ_bc]")
    hist = [x.copy()]
    step = np.inf
    message = f"{iterations} iterations, β = {beta:g}"
    k = 0
    for k in range(1, iterations + 1):
        try:
            x_new = newton_step(x, obs.p_base, obs.p_cam, beta)
        except np.linalg.LinAlgError:
            message = f"singular J_fᵀ J_f at iteration {k}"
            k -= 1
            break
        if not np.all(np.isfinite(x_new)) or np.max(np.abs(x_new[:3])) > 1e6:
            message = f"diverged at iteration {k}"
            x = x_new
            hist.append(x.copy())
            break
        step = float(np.max(np.abs(x_new - x)))
        x = x_new
        hist.append(x.copy())
    R = euler_zyx_to_matrix(x[3:]) if np.all(np.isfinite(x)) else np.full((3, 3), np.nan)
    p = x[:3]
    finite = bool(np.all(np.isfinite(R)) and np.all(np.isfinite(p)))
    converged = finite and step < tol
    if finite and not converged and message.startswith(f"{iterations} "):
        message += f"; last step {step:.2g} ≥ tol"
    res = residuals(R, p, obs.p_base, obs.p_cam) if finite else \
        np.full((len(obs), 3), np.nan)
    cov = pose_covariance(R, p, obs.p_base, obs.p_cam) if finite else None
    return Solution("newton", R, p, res, np.ones(len(obs), dtype=bool), cov, converged, k,
                    message, history=np.array(hist))
