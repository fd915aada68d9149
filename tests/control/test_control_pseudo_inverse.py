"""Weighted pseudo-inverse (3.7) and the null-space term of (3.28)."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.control.pseudo_inverse import null_space_term, weighted_pseudo_inverse


@pytest.mark.parametrize("m", [3, 6])
def test_matches_closed_form_and_weighted_pinv(chain, rng, m):
    for _ in range(50):
        q = rng.uniform(chain.lower, chain.upper)
        J = chain.fk_jacobian(q)[1][:m]
        w_inv = 1.0 / (1.0 + rng.exponential(5.0, chain.n))
        Jw = weighted_pseudo_inverse(J, w_inv)
        W_inv = np.diag(w_inv)
        closed = W_inv @ J.T @ np.linalg.inv(J @ W_inv @ J.T)  # (3.7) as printed
        assert np.allclose(Jw, closed, atol=1e-10, rtol=1e-8)
        # independent: W^{-1/2} pinv(J W^{-1/2}) is the minimum-‖W^{1/2}u‖ solution
        S = np.diag(np.sqrt(w_inv))
        assert np.allclose(Jw, S @ np.linalg.pinv(J @ S), atol=1e-9, rtol=1e-7)
        assert np.allclose(J @ Jw, np.eye(m), atol=1e-10)


def test_unweighted_is_moore_penrose(chain, q0):
    J = chain.fk_jacobian(q0)[1]
    assert np.allclose(weighted_pseudo_inverse(J, np.ones(chain.n)), np.linalg.pinv(J),
                       atol=1e-10)


def test_damped_form(chain, q0):
    J = chain.fk_jacobian(q0)[1]
    w_inv = np.linspace(0.2, 1.0, chain.n)
    lam = 0.05
    ref = np.diag(w_inv) @ J.T @ np.linalg.inv(J @ np.diag(w_inv) @ J.T + lam**2 * np.eye(6))
    assert np.allclose(weighted_pseudo_inverse(J, w_inv, lam), ref, atol=1e-10)
    # damping trades exactness for bounded velocities
    assert not np.allclose(J @ weighted_pseudo_inverse(J, w_inv, lam), np.eye(6), atol=1e-6)


def test_null_space_term_moves_no_task_coordinate(chain, rng):
    for _ in range(50):
        q = rng.uniform(chain.lower, chain.upper)
        J = chain.fk_jacobian(q)[1]
        w_inv = 1.0 / (1.0 + rng.exponential(5.0, chain.n))
        Jw = weighted_pseudo_inverse(J, w_inv)
        y = rng.normal(size=chain.n) * 10
        z = null_space_term(J, Jw, y)
        assert np.allclose(z, (np.eye(chain.n) - Jw @ J) @ y, atol=1e-10)
        assert np.abs(J @ z).max() < 1e-9
