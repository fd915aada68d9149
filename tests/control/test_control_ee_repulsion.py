"""End-effector repulsion (3.47)-(3.50) against a brute-force reference."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from hri_tools.control.ee_repulsion import ee_repulsion, repulsion_magnitude, v_mag

V_MAX, RHO, B = 0.35, 0.6, 9.0


def test_magnitude_limits():
    """v_mag(0) = v_max/(1 + e^{−b}) ≈ v_max; v_mag(ρ) = v_max/(1 + e^{b}) ≈ 0; 0 beyond ρ."""
    assert v_mag(0.0, V_MAX, RHO, B) == pytest.approx(V_MAX / (1 + np.exp(-B)), rel=1e-14)
    assert v_mag(0.0, V_MAX, RHO, B) == pytest.approx(V_MAX, rel=2e-4)
    assert v_mag(RHO, V_MAX, RHO, B) == pytest.approx(V_MAX / (1 + np.exp(B)), rel=1e-12)
    assert v_mag(RHO / 2, V_MAX, RHO, B) == pytest.approx(V_MAX / 2)
    assert v_mag(RHO + 1e-9, V_MAX, RHO, B) == 0.0
    assert v_mag(10.0, V_MAX, RHO, B) == 0.0
    d = np.linspace(0, RHO, 200)
    v = repulsion_magnitude(d, V_MAX, RHO, B)
    assert np.all(np.diff(v) < 0) and np.all(v <= V_MAX)


def test_figure_3_4_family():
    """Fig. 3.4: b from 1 to 10, v_max = 2, ρ = 0.3: steeper with b, all through v_max/2."""
    d = np.array([0.05, 0.25])
    prev = None
    for b in range(1, 11):
        v = repulsion_magnitude(d, 2.0, 0.3, float(b))
        assert v_mag(0.15, 2.0, 0.3, float(b)) == pytest.approx(1.0)
        if prev is not None:
            assert v[0] > prev[0] and v[1] < prev[1]
        prev = v


def _reference(p_e, P):
    eta = p_e - P
    d = np.linalg.norm(eta, axis=1)
    inside = d <= RHO
    if not inside.any():
        return np.zeros(3), d.min() if len(d) else np.inf
    mags = np.array([V_MAX / (1 + np.exp((2 * x / RHO - 1) * B)) for x in d[inside]])
    f_t = (mags[:, None] * eta[inside] / d[inside][:, None]).sum(axis=0)  # (3.47), (3.49)
    dmin = d.min()
    return V_MAX / (1 + np.exp((2 * dmin / RHO - 1) * B)) * f_t / np.linalg.norm(f_t), dmin


def test_matches_brute_force_and_is_bounded(rng):
    for _ in range(200):
        p_e = rng.normal(size=3)
        P = p_e + rng.normal(0, 0.4, (rng.integers(1, 300), 3))
        res = ee_repulsion(p_e, P, V_MAX, RHO, B)
        ref, dmin = _reference(p_e, P)
        assert np.allclose(res.f_r, ref, atol=1e-13)
        assert res.d_min == pytest.approx(dmin)
        assert np.linalg.norm(res.f_r) <= V_MAX  # bounded by v_max
        assert res.n_within == int(np.sum(np.linalg.norm(P - p_e, axis=1) <= RHO))


def test_single_point_pushes_away_with_the_nearest_magnitude():
    p_e = np.array([1.0, 0.5, 1.2])
    p_o = p_e + np.array([0.1, -0.2, 0.05])
    res = ee_repulsion(p_e, p_o[None], V_MAX, RHO, B)
    away = (p_e - p_o) / np.linalg.norm(p_e - p_o)
    assert np.allclose(res.f_r / np.linalg.norm(res.f_r), away)
    assert np.linalg.norm(res.f_r) == pytest.approx(v_mag(np.linalg.norm(p_e - p_o), V_MAX,
                                                           RHO, B))
    many = ee_repulsion(p_e, np.repeat(p_o[None], 50, axis=0), V_MAX, RHO, B)
    assert np.allclose(many.f_r, res.f_r)  # (3.50): not 50 times larger


def test_no_point_within_rho_and_degenerate_cases():
    p_e = np.zeros(3)
    res = ee_repulsion(p_e, np.array([[1.0, 0, 0]]), V_MAX, RHO, B)
    assert np.all(res.f_r == 0) and res.d_min == pytest.approx(1.0) and res.n_within == 0
    empty = ee_repulsion(p_e, np.zeros((0, 3)), V_MAX, RHO, B)
    assert np.all(empty.f_r == 0) and np.isinf(empty.d_min) and empty.nearest == -1
    cancel = ee_repulsion(p_e, np.array([[0.1, 0, 0], [-0.1, 0, 0]]), V_MAX, RHO, B)
    assert np.all(cancel.f_r == 0)
    on_top = ee_repulsion(p_e, np.array([[0.0, 0, 0]]), V_MAX, RHO, B)
    assert np.all(np.isfinite(on_top.f_r))
    bad = ee_repulsion(p_e, np.array([[np.nan, 0, 0], [0.2, 0, 0]]), V_MAX, RHO, B)
    assert bad.n_invalid == 1


def test_f_eo_is_minus_gradient_of_its_potential(rng):
    """(3.47): f_EO = −∇U_EO with U_EO(p) = ∫_d^ρ v_mag(s) ds, by central differences in p."""
    def potential(p, p_o):
        d = np.linalg.norm(p - p_o)
        return quad(lambda s: v_mag(s, V_MAX, RHO, B), d, RHO, epsabs=1e-13,
                    epsrel=1e-12)[0] if d < RHO else 0.0

    h = 1e-5
    for _ in range(5):
        p_o = rng.normal(size=3)
        p = p_o + rng.normal(size=3) * 0.15
        f = ee_repulsion(p, p_o[None], V_MAX, RHO, B).f_r
        fd = np.array([-(potential(p + e, p_o) - potential(p - e, p_o)) / (2 * h)
                       for e in np.eye(3) * h])
        assert np.allclose(f, fd, atol=1e-7)
