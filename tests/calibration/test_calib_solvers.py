"""The three solvers against theory: exact recovery, global optimum, failures, outliers."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.calibration import (
    DegenerateGeometryError,
    Observations,
    kabsch,
    pose_error,
    so3,
    solve,
    solve_closed_form,
    solve_newton,
    solve_robust,
)
from hri_tools.calibration.newton import jacobian, objective
from hri_tools.calibration.noise import ray_covariance
from hri_tools.geometry.transforms import euler_zyx_to_matrix, homogeneous

R_TRUE = euler_zyx_to_matrix([0.0, 0.0, -np.pi / 2])
P_TRUE = np.array([0.2, -2.0, 1.0])


def make(rng, n=12, sigma=0.0, outliers=0):
    p_b = rng.uniform([-0.3, -0.4, 0.6], [0.7, 0.4, 1.4], size=(n, 3))
    p_c = (p_b - P_TRUE) @ R_TRUE
    p_c = p_c + rng.normal(0.0, sigma, p_c.shape) if sigma else p_c
    bad = np.zeros(n, dtype=bool)
    if outliers:
        idx = rng.choice(n, outliers, replace=False)
        p_c[idx] += rng.normal(0.0, 0.3, (outliers, 3)) + np.sign(rng.normal(size=(outliers, 3))
                                                                   ) * 0.1
        bad[idx] = True
    return Observations(p_b, p_c), bad


def test_newton_jacobian_4_8_matches_finite_differences(rng):
    obs, _ = make(rng)
    x = np.r_[P_TRUE + 0.1, 0.3, -0.4, -1.2]
    J = jacobian(x, obs.p_cam)
    h = 1e-6
    num = np.column_stack([(objective(x + h * e, obs.p_base, obs.p_cam)
                            - objective(x - h * e, obs.p_base, obs.p_cam)) / (2 * h)
                           for e in np.eye(6)])
    assert np.abs(J - num).max() < 1e-7
    assert np.array_equal(J[:, :3], -np.tile(np.eye(3), (len(obs), 1)))  # ∂f/∂p = −[I…I]ᵀ


@pytest.mark.parametrize("solver", ["newton", "closed-form", "robust"])
def test_noiseless_data_exact_recovery(solver, rng):
    obs, _ = make(rng)
    sol = solve(obs, solver, newton_start=np.r_[0.0, 0.0, 0.0, 0.5, 0.2, -1.0])
    dp, dr = pose_error(sol.T, homogeneous(R_TRUE, P_TRUE))
    assert dp < 1e-9 and dr < 1e-9
    assert sol.converged and sol.inliers.all()
    assert np.abs(sol.residuals).max() < 1e-9


def test_closed_form_is_the_global_least_squares_optimum(rng):
    obs, _ = make(rng, sigma=0.01)
    cf = solve_closed_form(obs)
    # no start: permuting the observations changes nothing
    perm = rng.permutation(len(obs))
    cf2 = solve_closed_form(Observations(obs.p_base[perm], obs.p_cam[perm]))
    assert pose_error(cf.T, cf2.T)[0] < 1e-12 and pose_error(cf.T, cf2.T)[1] < 1e-12
    # Newton from any converging start reaches the same minimum of (4.6), never a lower one
    cost = np.sum(cf.residuals**2)
    for _ in range(10):
        x0 = np.r_[rng.uniform(-3, 3, 3), rng.uniform(-np.pi, np.pi),
                   rng.uniform(-1.2, 1.2), rng.uniform(-np.pi, np.pi)]
        nw = solve_newton(obs, x0)
        assert np.sum(nw.residuals**2) >= cost - 1e-12
        if nw.converged:
            dp, dr = pose_error(nw.T, cf.T)
            assert dp < 1e-8 and dr < 1e-8
    # a random rotation nearby is worse
    R_off = so3.exp([0.01, 0, 0]) @ cf.R
    assert np.sum((obs.p_base - cf.p - obs.p_cam @ R_off.T) ** 2) > cost


def test_closed_form_is_equivariant_under_a_base_frame_change(rng):
    obs, _ = make(rng, sigma=0.01)
    G = homogeneous(so3.exp([0.3, -1.0, 2.0]), [1.0, -2.0, 0.5])
    moved = Observations(obs.p_base @ G[:3, :3].T + G[:3, 3], obs.p_cam)
    a, b = solve_closed_form(obs), solve_closed_form(moved)
    dp, dr = pose_error(G @ a.T, b.T)
    assert dp < 1e-12 and dr < 1e-12


def test_kabsch_never_returns_a_reflection(rng):
    B = rng.normal(size=(6, 3))
    R, _ = kabsch(B, B * [1, 1, -1])  # best fit would be a mirror
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_newton_can_fail_where_robust_converges(rng):
    obs, _ = make(rng, sigma=0.002)
    truth = homogeneous(R_TRUE, P_TRUE)
    # a start at the Euler singularity (ι = π/2): J_fᵀ J_f is singular, (4.9) stops
    nw = solve_newton(obs, [0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0])
    assert not nw.converged and "singular" in nw.message
    assert pose_error(nw.T, truth)[1] > 1.0
    # a small step β does not get there in 50 iterations from far away
    slow = solve_newton(obs, [2.0, 2.0, 2.0, 2.5, 0.5, 2.5], beta=0.1)
    assert not slow.converged
    rb = solve_robust(obs)
    assert rb.converged
    dp, dr = pose_error(rb.T, truth)
    assert dp < 0.01 and dr < np.radians(0.5)


def test_robust_rejects_injected_outliers(rng):
    obs, bad = make(rng, n=40, sigma=0.002, outliers=8)  # 20% wrong
    truth = homogeneous(R_TRUE, P_TRUE)
    rb = solve_robust(obs)
    assert np.array_equal(~rb.inliers, bad)
    dp, dr = pose_error(rb.T, truth)
    assert dp < 0.005 and dr < np.radians(0.3)
    cf = solve_closed_form(obs)
    assert pose_error(cf.T, truth)[0] > 5 * dp  # least squares is pulled away
    assert len(rb.residuals) == len(obs)


def test_robust_uses_per_axis_weights(rng):
    # noise 20× larger along the viewing ray: weighting by Σ_i beats plain least squares
    n, trials = 15, 40
    err_w, err_u = [], []
    for _ in range(trials):
        p_b = rng.uniform([-0.3, -0.4, 0.6], [0.7, 0.4, 1.4], size=(n, 3))
        p_c = (p_b - P_TRUE) @ R_TRUE
        cov = ray_covariance(p_c, 0.02, 0.001)
        p_c = p_c + np.einsum("nij,nj->ni", np.linalg.cholesky(cov), rng.normal(size=(n, 3)))
        w = solve_robust(Observations(p_b, p_c, cov))
        u = solve_closed_form(Observations(p_b, p_c))
        err_w.append(np.linalg.norm(w.p - P_TRUE))
        err_u.append(np.linalg.norm(u.p - P_TRUE))
    assert np.median(err_w) < 0.6 * np.median(err_u)


def test_too_few_or_collinear_observations(rng):
    obs, _ = make(rng, n=2)
    with pytest.raises(DegenerateGeometryError, match="at least 3"):
        solve(obs, "robust")
    t = np.linspace(0, 1, 6)[:, None]
    line = P_TRUE + t * [0.3, 2.0, 0.1]
    near = line + rng.normal(0, 1e-4, line.shape)
    for pts in (line, near):
        o = Observations(pts, (pts - P_TRUE) @ R_TRUE)
        for s in ("robust", "closed-form", "newton"):
            with pytest.raises(DegenerateGeometryError, match="condition number"):
                solve(o, s)
