"""Robust solver: closed form, then Levenberg-Marquardt on SO(3) × R³ with a robust
loss on noise-whitened residuals, and outlier rejection.

1. Start: the weighted closed form (:func:`kabsch`) or, if better, the least
   median of squares over random 3-point closed forms (robust to < 50% outliers).
2. LM (IRLS form) on Σ ρ(d_i²/s²), d_i = ‖e_i‖ the Mahalanobis norm of the
   observation's residual under its camera-frame covariance Σ_i (per-axis
   weights from the depth noise model; see :mod:`covariance`), s a robust scale
   (median d_i / 1.5382, the median of a χ₃ variable) and ρ Cauchy's loss.
   One loss per observation: a bad detection spoils all three coordinates.
3. Reject observations with d_i > ``reject`` · s (4.03 = √χ²₃(0.999)), refit with
   the plain quadratic loss on the inliers, repeat until the inlier set is stable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hri_tools.calibration import so3
from hri_tools.calibration.closed_form import kabsch, scalar_weights
from hri_tools.calibration.conditioning import check_points
from hri_tools.calibration.covariance import (
    pose_covariance,
    whitened,
    whitened_residuals,
    whitening,
)
from hri_tools.calibration.observations import Observations
from hri_tools.calibration.solution import Solution, residuals

Array = NDArray[np.float64]

CHI3_MEDIAN = 1.5381722  # median of the χ distribution with 3 degrees of freedom


@dataclass(frozen=True)
class RobustOptions:
    """Loss (``cauchy``, ``huber`` or ``linear``) and its scale c (in units of s);
    rejection threshold (units of s); LM and consensus settings."""

    loss: str = "cauchy"
    loss_scale: float = 2.0
    reject: float = 4.03
    rounds: int = 10
    max_iterations: int = 100
    consensus_samples: int = 200
    seed: int = 0


def _rho(z: Array, loss: str, c: float) -> tuple[Array, Array]:
    """ρ(z) and ρ'(z) for z = d²/s² (ρ(z) ≈ z for small z)."""
    c2 = c * c
    if loss == "linear":
        return z, np.ones_like(z)
    if loss == "cauchy":
        return c2 * np.log1p(z / c2), 1.0 / (1.0 + z / c2)
    if loss == "huber":
        r = np.sqrt(z)
        small = r <= c
        return np.where(small, z, 2.0 * c * r - c2), np.where(small, 1.0, c / np.maximum(r, 1e-300))
    raise ValueError(f"unknown loss {loss!r} (cauchy, huber, linear)")


def mahalanobis(R: Array, p: Array, obs: Observations, L_inv: Array) -> Array:
    """d_i = ‖L_i⁻¹ R_bcᵀ f_i‖ for every observation."""
    return np.linalg.norm(whitened_residuals(R, p, obs.p_base, obs.p_cam, L_inv), axis=1)


def robust_scale(d: Array) -> float:
    """s = median(d_i) / median(χ₃): the σ multiplier if d_i/s ~ χ₃."""
    return float(max(np.median(d) / CHI3_MEDIAN, 1e-12))


def levenberg_marquardt(R: Array, p: Array, obs: Observations, L_inv: Array, scale: float,
                        loss: str, c: float, max_iterations: int = 100
                        ) -> tuple[Array, Array, int, bool]:
    """Minimise Σ ρ(d_i²/s²) by LM with IRLS weights ρ'(d_i²/s²); rotation updated as
    R ← exp(Q(δθ)) R. Returns (R, p, iterations, converged)."""
    def cost(R_: Array, p_: Array) -> float:
        z = mahalanobis(R_, p_, obs, L_inv) ** 2 / scale**2
        return float(np.sum(_rho(z, loss, c)[0]))

    lam = 1e-3
    f = cost(R, p)
    for it in range(1, max_iterations + 1):
        e, J = whitened(R, p, obs.p_base, obs.p_cam, L_inv)
        z = np.sum(e * e, axis=1) / scale**2
        w = _rho(z, loss, c)[1]
        A = np.einsum("n,nki,nkj->ij", w, J, J)
        g = np.einsum("n,nki,nk->i", w, J, e)
        improved = False
        for _ in range(20):
            try:
                delta = -np.linalg.solve(A + lam * np.diag(np.diag(A)), g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            R_new = so3.exp(delta[3:]) @ R
            p_new = p + delta[:3]
            f_new = cost(R_new, p_new)
            if f_new <= f:
                small = np.max(np.abs(delta)) < 1e-12 or f - f_new <= 1e-15 * max(f, 1e-300)
                R, p, f = R_new, p_new, f_new
                lam = max(lam / 3.0, 1e-12)
                improved = True
                if small:
                    return R, p, it, True
                break
            lam *= 10.0
        if not improved:
            return R, p, it, True  # no descent direction left: a minimum at this precision
    return R, p, max_iterations, False


def _consensus_start(obs: Observations, L_inv: Array, samples: int, seed: int
                     ) -> tuple[Array, Array, float]:
    """Least median of squares over ``samples`` random 3-point closed forms (seeded,
    vectorised Kabsch)."""
    rng = np.random.default_rng(seed)
    n = len(obs)
    idx = np.argsort(rng.random((samples, n)), axis=1)[:, :3]
    B, C = obs.p_base[idx], obs.p_cam[idx]  # (S, 3, 3)
    area = np.linalg.norm(np.cross(B[:, 1] - B[:, 0], B[:, 2] - B[:, 0]), axis=1)
    good = area > 1e-9
    if not np.any(good):
        return np.eye(3), np.zeros(3), np.inf
    B, C = B[good], C[good]
    b, c = B.mean(axis=1), C.mean(axis=1)
    H = np.einsum("sni,snj->sij", C - c[:, None], B - b[:, None])
    U, _, Vt = np.linalg.svd(H)
    V = np.swapaxes(Vt, 1, 2)
    d = np.sign(np.linalg.det(V @ np.swapaxes(U, 1, 2)))
    d[d == 0] = 1.0
    D = np.zeros((len(d), 3, 3))
    D[:, 0, 0] = D[:, 1, 1] = 1.0
    D[:, 2, 2] = d
    R = V @ D @ np.swapaxes(U, 1, 2)
    p = b - np.einsum("sij,sj->si", R, c)
    rc = np.einsum("snj,sjk->snk", obs.p_base[None] - p[:, None], R) - obs.p_cam[None]
    e = np.einsum("nij,snj->sni", L_inv, rc)
    med = np.median(np.linalg.norm(e, axis=2), axis=1)
    k = int(np.argmin(med))
    return R[k], p[k], float(med[k])


def solve_robust(obs: Observations, options: RobustOptions | None = None, *,
                 check: bool = True) -> Solution:
    """Closed form, robust LM, outlier rejection and a final quadratic refit on inliers.

    The covariance is the a-posteriori one of the final fit on the inliers
    (:func:`pose_covariance` with Σ_i).
    """
    opt = options or RobustOptions()
    if check:
        check_points(obs.p_base, obs.source)
    n = len(obs)
    L_inv = whitening(obs.cov_cam, n)
    R, p = kabsch(obs.p_base, obs.p_cam, scalar_weights(obs))
    start = "closed form"
    med = float(np.median(mahalanobis(R, p, obs, L_inv)))
    if n > 3 and opt.consensus_samples > 0:
        Rc, pc, medc = _consensus_start(obs, L_inv, opt.consensus_samples, opt.seed)
        if medc < med:
            R, p, med, start = Rc, pc, medc, "consensus"
    scale = robust_scale(mahalanobis(R, p, obs, L_inv))
    R, p, iters, conv = levenberg_marquardt(R, p, obs, L_inv, scale, opt.loss, opt.loss_scale,
                                            opt.max_iterations)
    inliers = np.ones(n, dtype=bool)
    rounds = 0
    for rounds in range(1, opt.rounds + 1):
        d = mahalanobis(R, p, obs, L_inv)
        scale = robust_scale(d[inliers]) if rounds > 1 else robust_scale(d)
        new = d <= opt.reject * scale
        if new.sum() < 3:
            new = np.zeros(n, dtype=bool)
            new[np.argsort(d)[:3]] = True
        sub = obs.subset(new)
        R, p, it2, conv2 = levenberg_marquardt(R, p, sub, L_inv[new], scale, "linear", 1.0,
                                               opt.max_iterations)
        iters += it2
        conv = conv2
        if np.array_equal(new, inliers) and rounds > 1:
            break
        inliers = new
    if check:
        check_points(obs.p_base[inliers], f"{obs.source} (inliers)")
    res = residuals(R, p, obs.p_base, obs.p_cam)
    cov = pose_covariance(R, p, obs.p_base[inliers], obs.p_cam[inliers],
                          None if obs.cov_cam is None else obs.cov_cam[inliers])
    msg = (f"start: {start}; {opt.loss} loss; {int((~inliers).sum())} rejected "
           f"(> {opt.reject:g} s); {rounds} round(s)")
    return Solution("robust", R, p, res, inliers, cov, conv, iters, msg)
