"""Link repulsion in the null space (method spec §3.1): distances, σ, its sign."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.config import ControllerConfig
from hri_tools.control import Controller, Regulation, Terms
from hri_tools.control.link_repulsion import LinkSegments, link_potential, repulsion_gain
from hri_tools.geometry.segment import closest_point_on_segment


def _cloud_near(chain, q, rng, n=60, spread=0.25):
    poses = chain.link_poses(q)
    centre = poses["arm_left_link_4_u"][:3, 3]
    return centre + rng.normal(0.0, spread, (n, 3))


@pytest.fixture(scope="module")
def field(chain, segments):
    return LinkSegments(chain, segments, 0.6, 0.05, "nearest")


def test_segments_of_the_chain(field, segments):
    assert "pedestal" not in field.names  # moved by no chain joint
    assert all(n.startswith(("torso", "arm_left")) for n in field.names)
    assert len(field.names) == 8
    for k, name in enumerate(field.names):  # η_lim = 0.6 + link radius
        assert field.eta_lim[k] == pytest.approx(0.6 + segments[name].radius)


def test_nearest_point_matches_brute_force(field, chain, q0, rng):
    for _ in range(20):
        q = rng.uniform(chain.lower, chain.upper)
        P = _cloud_near(chain, q, rng, 200)
        res = field.repulsion(q, P)
        ends = field.ends(chain.frames(q))
        for k in range(len(field.names)):
            closest, eta = closest_point_on_segment(ends[k, 0], ends[k, 1], P)
            j = int(np.argmin(eta))
            assert res.nearest[k] == j
            assert res.eta[k] == pytest.approx(eta[j], abs=1e-12)
            assert np.allclose(res.closest[k], closest[j], atol=1e-12)


def test_segment_ends_are_link_frame_origins(field, chain, segments, q0):
    poses = chain.link_poses(q0)
    ends = field.ends(chain.frames(q0))
    for k, name in enumerate(field.names):
        assert np.allclose(ends[k, 0], poses[segments[name].link][:3, 3], atol=1e-12)
        assert np.allclose(ends[k, 1], poses[segments[name].end][:3, 3], atol=1e-12)


def _sigma_direct(field, chain, q, P, mode):
    """σ = Σ g(η) J_lᵀ (p_l − p_o)/η with J_l from Chain.jacobian_at at p_l."""
    ends = field.ends(chain.frames(q))
    sigma = np.zeros(chain.n)
    for k, link in enumerate(field.links):
        closest, eta = closest_point_on_segment(ends[k, 0], ends[k, 1], P)
        sel = [int(np.argmin(eta))] if mode == "nearest" else range(len(P))
        for j in sel:
            if eta[j] > field.eta_lim[k]:
                continue
            J_l = chain.jacobian_at(q, link, closest[j])[:3]
            g = repulsion_gain(eta[j], field.eta_lim[k], field.k_lo)
            sigma += g * J_l.T @ (closest[j] - P[j]) / eta[j]
    return sigma


@pytest.mark.parametrize("mode", ["nearest", "sum"])
def test_sigma_matches_point_jacobians(chain, segments, rng, mode):
    field = LinkSegments(chain, segments, 0.6, 0.05, mode)
    for _ in range(20):
        q = rng.uniform(chain.lower, chain.upper)
        P = _cloud_near(chain, q, rng, 40)
        res = field.repulsion(q, P)
        ref = _sigma_direct(field, chain, q, P, mode)
        assert res.active
        assert np.allclose(res.sigma, ref, rtol=1e-9, atol=1e-9 * max(1.0, abs(ref).max()))


@pytest.mark.parametrize("mode", ["nearest", "sum"])
def test_sigma_is_minus_gradient_of_potential(chain, segments, rng, mode):
    """σ = −∂U/∂θ by central differences of the potential (3.44)-(3.46) + Khatib."""
    field = LinkSegments(chain, segments, 0.6, 0.05, mode)
    h = 1e-6
    checked = 0
    for _ in range(15):
        q = rng.uniform(chain.lower, chain.upper)
        P = _cloud_near(chain, q, rng, 30, 0.3)
        sigma = field.repulsion(q, P).sigma
        fd = np.zeros(chain.n)
        for i in range(chain.n):
            e = np.zeros(chain.n)
            e[i] = h
            fd[i] = -(field.potential(q + e, P) - field.potential(q - e, P)) / (2 * h)
        assert np.allclose(sigma, fd, rtol=1e-4, atol=1e-6 * max(1.0, abs(fd).max()))
        checked += 1
    assert checked == 15


def test_distance_gradient_by_finite_differences(field, chain, rng):
    """∇_θ η = J_lᵀ (p_l − p_o)/η, per link, against central differences of η(θ)."""
    h = 1e-7
    q = rng.uniform(chain.lower, chain.upper)
    p_o = _cloud_near(chain, q, rng, 1)
    res = field.repulsion(q, p_o)
    for k, link in enumerate(field.links):
        J_l = chain.jacobian_at(q, link, res.closest[k])[:3]
        grad = J_l.T @ (res.closest[k] - p_o[0]) / res.eta[k]
        fd = np.zeros(chain.n)
        for i in range(chain.n):
            e = np.zeros(chain.n)
            e[i] = h
            fd[i] = (field.repulsion(q + e, p_o).eta[k] - field.repulsion(q - e, p_o).eta[k]) / (
                2 * h)
        assert np.allclose(grad, fd, atol=1e-6)


def test_gain_is_derivative_of_potential():
    lim, k = 0.7, 0.05
    for eta in np.linspace(0.05, 0.69, 30):
        h = 1e-7
        dU = (link_potential(eta + h, lim, k) - link_potential(eta - h, lim, k)) / (2 * h)
        assert repulsion_gain(eta, lim, k) == pytest.approx(-dU, rel=1e-6)
    assert repulsion_gain(0.71, lim, k) == 0.0
    assert link_potential(0.71, lim, k) == 0.0


def test_zero_beyond_influence(field, chain, q0):
    far = chain.link_poses(q0)["arm_left_link_tool0"][:3, 3] + np.array([[5.0, 5.0, 5.0]])
    res = field.repulsion(q0, far)
    assert not res.active
    assert np.all(res.sigma == 0)
    empty = field.repulsion(q0, np.zeros((0, 3)))
    assert np.all(np.isinf(empty.eta)) and not empty.active


def _held_controller(chain, segments, cfg, q):
    p = chain.fk_jacobian(q)[0][:3, 3]
    return Controller(chain, segments, Regulation(p), cfg,
                      Terms(ee_repulsion=False, task_switch=False))


def test_one_step_with_zero_task_velocity_increases_eta(chain, segments, q0, rng):
    """[resolved] sign: σ = −Σ∇U pushes the links away. With the EE held (v = 0:
    regulation at the current position, m = 3), one step of (3.28) increases the
    distance of a link to an obstacle point 0.1 m from it; the sign printed in
    (3.42) would decrease it."""
    cfg = ControllerConfig(task="position")
    field = LinkSegments(chain, segments, cfg.eta_lim, cfg.k_lo)
    dt = 0.002
    for trial in range(60):
        q = q0 + rng.normal(0.0, 0.2, chain.n)
        k = 1 + trial % 7  # every link segment but the torso's
        ends = field.ends(chain.frames(q))
        mid = ends[k, 0] + rng.uniform(0.2, 0.8) * (ends[k, 1] - ends[k, 0])
        side = np.cross(ends[k, 1] - ends[k, 0], rng.normal(size=3))
        p_o = (mid + 0.1 * side / np.linalg.norm(side))[None]
        ctl = _held_controller(chain, segments, cfg, q)
        u, rec = ctl.step(q, p_o, 0.0, dt)
        assert np.allclose(rec.e_p, 0.0, atol=1e-12)  # v = 0
        assert np.linalg.norm(rec.sigma) > 0
        before = field.repulsion(q, p_o).eta
        after = field.repulsion(q + u * dt, p_o).eta
        assert after[k] > before[k]
        assert after.min() > before.min()
        assert field.repulsion(q - u * dt, p_o).eta[k] < before[k]


@pytest.mark.parametrize("task", ["position", "pose"])
def test_one_step_with_zero_task_velocity_lowers_the_potential(chain, segments, q0, rng, task):
    """dU = −σᵀ (I − J_w†J) W⁻¹ σ dt ≤ 0, since (I − J_w†J) W⁻¹ is positive
    semi-definite: the total potential falls for any cloud, m = 3 or 6."""
    cfg = ControllerConfig(task=task)
    field = LinkSegments(chain, segments, cfg.eta_lim, cfg.k_lo)
    for _ in range(20):
        q = q0 + rng.normal(0, 0.1, chain.n)
        P = _cloud_near(chain, q, rng, 50, 0.3)
        ctl = _held_controller(chain, segments, cfg, q)
        u, rec = ctl.step(q, P, 0.0, 1e-4)
        assert np.linalg.norm(rec.u) > 0
        assert field.potential(q + u * 1e-4, P) < field.potential(q, P)
