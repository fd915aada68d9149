"""Covariance of the estimate: Jacobian by finite differences; prediction vs the empirical
spread over seeded trials; composition to T_bd (4.10)-(4.11)."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.calibration import (
    Observations,
    pose_covariance,
    sigmas,
    so3,
    solve_closed_form,
    solve_robust,
)
from hri_tools.calibration.covariance import compose_covariance, whitened, whitening
from hri_tools.calibration.noise import ray_covariance
from hri_tools.geometry.transforms import euler_zyx_to_matrix

R_TRUE = euler_zyx_to_matrix([0.0, 0.0, -np.pi / 2])
P_TRUE = np.array([0.2, -2.0, 1.0])


def test_whitened_jacobian_matches_finite_differences(rng):
    p_b = rng.uniform(-1, 1, (7, 3))
    p_c = rng.uniform(-1, 1, (7, 3)) + np.array([0, 0, 2])
    cov = ray_covariance(p_c, rng.uniform(0.002, 0.02, 7), 0.001)
    L = whitening(cov, 7)
    R, p = so3.exp([0.2, -0.3, 0.1]), np.array([0.1, 0.2, -0.3])
    _, J = whitened(R, p, p_b, p_c, L)
    h = 1e-7
    for k in range(6):
        d = np.zeros(6)
        d[k] = h
        ep, _ = whitened(so3.exp(d[3:]) @ R, p + d[:3], p_b, p_c, L)
        em, _ = whitened(so3.exp(-d[3:]) @ R, p - d[:3], p_b, p_c, L)
        assert np.abs((ep - em) / (2 * h) - J[:, :, k]).max() < 1e-4 * np.abs(J).max()


def _errors(sol):
    return np.r_[sol.p - P_TRUE, so3.log(sol.R @ R_TRUE.T)]


@pytest.mark.parametrize("weighted", [False, True])
def test_covariance_matches_the_empirical_spread(weighted):
    geo = np.random.default_rng(7)
    n = 20
    p_b = geo.uniform([-0.3, -0.4, 0.6], [0.7, 0.4, 1.4], size=(n, 3))
    p_c0 = (p_b - P_TRUE) @ R_TRUE
    cov = ray_covariance(p_c0, 0.006, 0.0015) if weighted else \
        np.broadcast_to(np.eye(3) * 0.003**2, (n, 3, 3)).copy()
    chol = np.linalg.cholesky(cov)
    errs, covs = [], []
    for t in range(300):
        rng = np.random.default_rng([11, t])
        p_c = p_c0 + np.einsum("nij,nj->ni", chol, rng.normal(size=(n, 3)))
        if weighted:
            sol = solve_robust(Observations(p_b, p_c, cov), check=False)
        else:
            sol = solve_closed_form(Observations(p_b, p_c), check=False)
        errs.append(_errors(sol))
        covs.append(sol.covariance)
    E = np.array(errs)
    C_pred = np.mean(covs, axis=0)
    C_emp = np.cov(E.T)
    ratio = np.diag(C_emp) / np.diag(C_pred)
    assert np.all((ratio > 0.75) & (ratio < 1.33)), ratio
    # the whole matrix too: δᵀ C⁻¹ δ averages 6 (χ²₆)
    m = np.mean([e @ np.linalg.solve(c, e) for e, c in zip(E, covs, strict=True)])
    assert 5.0 < m < 7.5


def test_sigmas_units():
    C = np.diag([1e-6, 4e-6, 9e-6, np.radians(0.1) ** 2, 0.0, np.radians(2.0) ** 2])
    s = sigmas(C)
    assert s.position_mm == pytest.approx([1.0, 2.0, 3.0])
    assert s.rotation_deg == pytest.approx([0.1, 0.0, 2.0])


def test_compose_covariance_by_sampling(rng):
    A = rng.normal(size=(6, 6)) * [1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2]
    C = A @ A.T
    R, p_cd = so3.exp([0.1, 0.4, -2.0]), np.array([0.025, 0.0, 0.0])
    samples = rng.multivariate_normal(np.zeros(6), C, 20000)
    out = []
    for s in samples:
        Rs = so3.exp(s[3:]) @ R
        p_bd = s[:3] + Rs @ p_cd  # (4.10) with p̂_bc = 0
        out.append(np.r_[p_bd - R @ p_cd, s[3:]])
    emp = np.cov(np.array(out).T)
    pred = compose_covariance(C, R, p_cd)
    assert np.allclose(emp, pred, atol=0.05 * np.abs(pred).max())


def test_covariance_is_none_when_underdetermined():
    line = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0.0]])
    noisy = line + 0.01 * np.array([[0, 1, 0], [0, 0, 1], [0, -1, 0], [0, 0, -1]])
    # rotation about the line is free: singular information matrix
    assert pose_covariance(np.eye(3), np.zeros(3), line, noisy) is None
    assert pose_covariance(np.eye(3), np.zeros(3), line[:2], line[:2]) is None
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0], [1, 1, 0.2]])
    assert pose_covariance(np.eye(3), np.zeros(3), tri, tri + 0.001).shape == (6, 6)
