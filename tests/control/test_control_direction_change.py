"""Algorithm I (resolved): direction change of the repulsive vector."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hri_tools.control.direction_change import change_direction, orthogonal_unit, turn_angle

FMAX, C = 1.0, 9.0


def _unit(v):
    return v / np.linalg.norm(v)


def test_unchanged_when_fdot_is_zero_or_obstacle_recedes(rng):
    for _ in range(100):
        f = rng.normal(size=3)
        res = change_direction(f, np.zeros(3), FMAX, C)
        assert np.array_equal(res.f_r_mod, f) and not res.modified
        fd = rng.normal(size=3)
        if f @ fd <= 0:  # β ≥ π/2
            res = change_direction(f, fd, FMAX, C)
            assert np.array_equal(res.f_r_mod, f) and not res.modified
    assert np.array_equal(change_direction(np.zeros(3), np.ones(3), FMAX, C).f_r_mod,
                          np.zeros(3))


def test_gamma_is_beta_at_zero_rate_and_half_pi_at_max():
    """[resolved] (π/2 − β): γ → β as ‖ḟ_r‖ → 0 (up to the sigmoid's e^{−c}),
    γ → π/2 as ‖ḟ_r‖ → ḟ_r,max."""
    for beta in np.linspace(0.0, math.pi / 2 - 0.01, 20):
        g0 = turn_angle(beta, 0.0, FMAX, C)
        assert abs(g0 - beta) <= (math.pi / 2 - beta) / (1 + math.exp(C)) + 1e-15
        gmax = turn_angle(beta, FMAX, FMAX, C)
        assert abs(gmax - math.pi / 2) < math.radians(0.1)
        assert beta <= turn_angle(beta, 0.5 * FMAX, FMAX, C) <= math.pi / 2
    assert turn_angle(0.3, 0.5, FMAX, C) == pytest.approx(0.3 + (math.pi / 2 - 0.3) / 2)


def test_orthogonal_to_fdot_at_max_rate(rng):
    """For ‖ḟ_r‖ ≥ ḟ_r,max: f_r,mod within 0.1° of orthogonal to ḟ_r, ‖f_r‖ kept."""
    n = 0
    while n < 200:
        f = rng.normal(size=3)
        fd = rng.normal(size=3)
        if f @ fd <= 0:
            continue
        fd = _unit(fd) * FMAX * rng.uniform(1.0, 5.0)
        res = change_direction(f, fd, FMAX, C)
        ang = math.degrees(math.acos(np.clip(_unit(res.f_r_mod) @ _unit(fd), -1, 1)))
        assert abs(ang - 90.0) < 0.1
        assert np.linalg.norm(res.f_r_mod) == pytest.approx(np.linalg.norm(f))
        # in the plane of f_r and ḟ_r, on f_r's side of ḟ_r's normal
        assert abs(np.cross(f, fd) @ res.f_r_mod) < 1e-9 * np.linalg.norm(f) * np.linalg.norm(fd)
        perp = f - (f @ _unit(fd)) * _unit(fd)
        assert res.f_r_mod @ perp > 0
        n += 1


def test_small_rate_returns_nearly_f_r(rng):
    f = np.array([0.2, 0.1, 0.0])
    fd = np.array([1e-9, 1e-9, 0.0])
    res = change_direction(f, fd, FMAX, C)
    assert res.modified
    assert np.allclose(res.f_r_mod, f, atol=1e-3 * np.linalg.norm(f))


def test_parallel_case_is_deterministic():
    f = np.array([0.0, 0.0, 0.3])
    fd = np.array([0.0, 0.0, 2.0])  # s ∥ r, β = 0
    a = change_direction(f, fd, FMAX, C)
    b = change_direction(f.copy(), fd.copy(), FMAX, C)
    assert np.array_equal(a.f_r_mod, b.f_r_mod)
    assert a.beta == 0.0
    assert abs(a.f_r_mod @ _unit(fd)) < 1e-3 * 0.3  # ≈ orthogonal at the max rate
    assert np.linalg.norm(a.f_r_mod) == pytest.approx(0.3)
    t = orthogonal_unit(np.array([0.0, 0.0, 1.0]))
    assert np.allclose(np.abs(t), [1.0, 0.0, 0.0])
    for s in np.eye(3):
        t = orthogonal_unit(s)
        assert abs(t @ s) < 1e-15 and np.linalg.norm(t) == pytest.approx(1.0)
