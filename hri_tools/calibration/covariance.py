"""Uncertainty of the estimate: whitened residuals of (4.2), their Jacobian, and the
pose covariance with its 1σ in mm and degrees.

Perturbation: p_bc = p̂ + δp, R_bc = exp(Q(δθ)) R̂ (δθ in the base frame). With
camera-frame covariances Σ_i = L_i L_iᵀ of p_c,i the whitened residual is
e_i = L_i⁻¹ (R_bcᵀ (p_b,i − p_bc) − p_c,i) = L_i⁻¹ R_bcᵀ f_i, f_i of (4.6), with
∂e_i/∂δp = −L_i⁻¹ R̂ᵀ and ∂e_i/∂δθ = L_i⁻¹ R̂ᵀ Q(p_b,i − p̂).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.transforms import skew

Array = NDArray[np.float64]


def whitening(cov_cam: ArrayLike | None, n: int) -> Array:
    """L_i⁻¹ (N, 3, 3) for camera-frame covariances Σ_i = L_i L_iᵀ (identity if None)."""
    if cov_cam is None:
        return np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    C = np.asarray(cov_cam, dtype=float)
    L = np.linalg.cholesky(C)
    return np.linalg.inv(L)


def whitened_residuals(R: Array, p: Array, p_base: Array, p_cam: Array, L_inv: Array
                       ) -> Array:
    """Whitened residuals e_i = L_i⁻¹ (R_bcᵀ (p_b,i − p_bc) − p_c,i), (N, 3)."""
    rc = (p_base - p) @ R - p_cam
    return np.einsum("nij,nj->ni", L_inv, rc)


def skews(V: Array) -> Array:
    """Q(v) for each row of V, (N, 3, 3)."""
    Q = np.zeros((len(V), 3, 3))
    Q[:, 0, 1], Q[:, 0, 2], Q[:, 1, 2] = -V[:, 2], V[:, 1], -V[:, 0]
    Q[:, 1, 0], Q[:, 2, 0], Q[:, 2, 1] = V[:, 2], -V[:, 1], V[:, 0]
    return Q


def whitened(R: Array, p: Array, p_base: Array, p_cam: Array, L_inv: Array
             ) -> tuple[Array, Array]:
    """Whitened residuals e (N, 3) and Jacobian ∂e/∂(δp, δθ) (N, 3, 6)."""
    d = p_base - p
    e = whitened_residuals(R, p, p_base, p_cam, L_inv)
    LR = L_inv @ R.T  # (N, 3, 3)
    J = np.concatenate([-LR, LR @ skews(d)], axis=2)
    return e, J


def pose_covariance(R: Array, p: Array, p_base: Array, p_cam: Array,
                    cov_cam: ArrayLike | None = None, weights: ArrayLike | None = None,
                    scale: float | None = None) -> Array | None:
    """Covariance (6, 6) of (δp, δθ): s² (Σ ω_i J_iᵀ J_i)⁻¹ at the estimate.

    ``s²`` is ``scale``² if given, else the a-posteriori variance factor
    Σ ω_i ‖e_i‖² / (3N − 6) (so an isotropic, unit Σ gives σ² of the residuals).
    None if N < 3 or the information matrix is singular.
    """
    n = len(p_base)
    if n < 3:
        return None
    L_inv = whitening(cov_cam, n)
    e, J = whitened(R, p, p_base, p_cam, L_inv)
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    A = np.einsum("n,nki,nkj->ij", w, J, J)
    dof = 3 * n - 6
    if scale is not None:
        s2 = float(scale) ** 2
    elif dof > 0:
        s2 = float(np.einsum("n,ni,ni->", w, e, e)) / dof
    else:
        return None
    try:
        if np.linalg.cond(A) > 1e14:
            return None
        return s2 * np.linalg.inv(A)
    except np.linalg.LinAlgError:
        return None


@dataclass(frozen=True)
class PoseSigma:
    """1σ of the position (mm, base-frame x, y, z) and rotation (deg, about base x, y, z)."""

    position_mm: Array
    rotation_deg: Array

    @property
    def position_total_mm(self) -> float:
        """√(trace) of the position covariance (mm)."""
        return float(np.linalg.norm(self.position_mm))

    @property
    def rotation_total_deg(self) -> float:
        """√(trace) of the rotation covariance (deg)."""
        return float(np.linalg.norm(self.rotation_deg))


def sigmas(cov: ArrayLike) -> PoseSigma:
    """1σ from a (6, 6) covariance over (δp [m], δθ [rad])."""
    C = np.asarray(cov, dtype=float)
    sd = np.sqrt(np.maximum(np.diag(C), 0.0))
    return PoseSigma(1000.0 * sd[:3], np.degrees(sd[3:]))


def compose_covariance(cov_bc: ArrayLike, R_bc: Array, p_cd: ArrayLike) -> Array:
    """Covariance of T_bd = T_bc T_cd, (4.10)-(4.11), with T_cd exact:
    δp_bd = δp − Q(R_bc p_cd) δθ, δθ_bd = δθ."""
    A = np.eye(6)
    A[:3, 3:] = -skew(R_bc @ np.asarray(p_cd, dtype=float))
    C = np.asarray(cov_bc, dtype=float)
    return A @ C @ A.T
