"""The controller in closed loop with the kinematic plant θ̇ = u (3.1), against theory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hri_tools.config import ControllerConfig
from hri_tools.control import (
    ControlInputError,
    Controller,
    Regulation,
    Status,
    Terms,
)
from hri_tools.geometry import quaternion as quat

P0 = np.array([0.816, 0.656, 1.337])


def _ctl(chain, segments, ref, task="position", terms=None, **cfg):
    return Controller(chain, segments, ref, ControllerConfig(task=task, **cfg), terms)


@pytest.mark.parametrize("task", ["position", "pose"])
def test_position_error_decays_exponentially_at_10_khz(chain, segments, q0, task, integrate):
    """Theorem 2 / (3.15): ė_p = −K_p e_p, so e_p(t) = exp(−K_p t) e_p(0)."""
    e0 = np.array([0.004, -0.003, 0.003])
    ctl = _ctl(chain, segments, Regulation(P0 + e0), task)
    dt = 1e-4
    _, recs = integrate(ctl, q0, 501, dt)
    ratio = np.linalg.norm(recs[500].e_p) / np.linalg.norm(e0)
    assert ratio == pytest.approx(math.exp(-50.0 * 0.05), rel=0.02)
    assert np.allclose(recs[500].e_p / np.linalg.norm(recs[500].e_p), e0 / np.linalg.norm(e0),
                       atol=1e-3)  # straight line
    assert all(r.status & int(Status.VELOCITY_SCALED) == 0 for r in recs)


def test_position_error_follows_zero_order_hold_at_500_hz(chain, segments, q0, integrate):
    """At dt = 2 ms: e_p,k = (1 − K_p dt)^k e_p,0, which differs from exp(−K_p t) by 14 %."""
    e0 = np.array([0.004, 0.006, -0.005])
    ctl = _ctl(chain, segments, Regulation(P0 + e0), "pose")
    dt = 0.002
    _, recs = integrate(ctl, q0, 26, dt)
    for k in (5, 10, 25):
        got = np.linalg.norm(recs[k].e_p) / np.linalg.norm(e0)
        assert got == pytest.approx((1 - 50.0 * dt) ** k, rel=0.02)
    assert abs(np.linalg.norm(recs[25].e_p) / np.linalg.norm(e0) - math.exp(-2.5)) > 0.1 * math.exp(
        -2.5)


def test_orientation_error_converges_as_theory(chain, segments, q0, integrate):
    """ω = K_o e_qv about a fixed axis: tan(ϑ/4) = tan(ϑ_0/4) exp(−K_o t/2), ‖e_qv‖ = sin(ϑ/2)."""
    T = chain.fk_jacobian(q0)[0]
    q_now = quat.from_matrix(T[:3, :3])
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    th0 = 0.4
    q_d = quat.product(quat.from_axis_angle(axis, th0), q_now)
    k_o = 2.0
    ctl = _ctl(chain, segments, Regulation(T[:3, 3], q_d), "pose", k_o=k_o)
    dt = 1e-3
    _, recs = integrate(ctl, q0, 2001, dt)
    for k in (0, 500, 1000, 2000):
        t = k * dt
        th = 4 * math.atan(math.tan(th0 / 4) * math.exp(-k_o * t / 2))
        assert np.linalg.norm(recs[k].e_o) == pytest.approx(math.sin(th / 2), rel=0.02)
        if np.linalg.norm(recs[k].e_o) > 1e-6:
            assert np.allclose(recs[k].e_o / np.linalg.norm(recs[k].e_o), axis, atol=1e-3)
        assert np.linalg.norm(recs[k].e_p) < 1e-5  # the position is held meanwhile
    # the default K_o = 0.05 is slow but e_qv falls monotonically (V̇ ≤ 0, (3.36))
    ctl = _ctl(chain, segments, Regulation(T[:3, 3] + 0.01, q_d), "pose")
    _, recs = integrate(ctl, q0, 300, 0.002)
    norms = np.array([np.linalg.norm(r.e_o) for r in recs])
    assert np.all(np.diff(norms[::10]) < 0)
    assert norms[-1] < norms[0] * math.exp(-0.05 / 2 * 0.6 * 0.9)


def test_null_space_term_changes_no_ee_velocity(chain, segments, q0, rng):
    """J u = v to 1e-9 with the link repulsion active (and J u_null = 0)."""
    checked = 0
    for task in ("position", "pose"):
        for _ in range(25):
            q = q0 + rng.normal(0, 0.15, chain.n)
            P = chain.link_poses(q)["arm_left_link_3_e"][:3, 3] + rng.normal(0, 0.2, (100, 3))
            ctl = _ctl(chain, segments, Regulation(P0 + rng.normal(0, 0.01, 3)), task,
                       Terms(velocity_limits=False, position_guard=False))
            u, rec = ctl.step(q, P, 0.0, 0.002)
            J = chain.fk_jacobian(q)[1][: 3 if task == "position" else 6]
            v = rec.v_p if task == "position" else np.concatenate([rec.v_p, rec.v_o])
            assert rec.status & int(Status.LINK_OBSTACLE)
            assert np.linalg.norm(rec.u_null) > 1e-3
            assert np.abs(J @ u - v).max() < 1e-9 * max(1.0, np.abs(v).max())
            assert np.abs(J @ rec.u_null).max() < 1e-9 * max(1.0, np.abs(rec.u_null).max())
            checked += 1
    assert checked == 50


def test_velocity_scaling_in_the_loop(chain, segments, q0):
    ctl = _ctl(chain, segments, Regulation(P0 + np.array([0.3, -0.2, 0.1])), "pose")
    u, rec = ctl.step(q0, None, 0.0, 0.002)
    assert rec.status & int(Status.VELOCITY_SCALED)
    assert np.all(np.abs(u) <= chain.velocity * (1 + 1e-12))
    assert np.allclose(u, rec.scale * (rec.u_task + rec.u_null))
    J = chain.fk_jacobian(q0)[1]
    v = np.concatenate([rec.v_p, rec.v_o])
    assert np.allclose(J @ u, rec.scale * v, atol=1e-9)  # same EE direction, slower


def test_no_joint_passes_a_limit_in_200_random_runs(chain, segments):
    rng = np.random.default_rng(7)
    lo, hi = chain.lower, chain.upper
    worst = 1.0
    for run in range(200):
        q = rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
        target = chain.fk_jacobian(rng.uniform(lo, hi))[0]
        task = "pose" if run % 2 else "position"
        ref = Regulation(target[:3, 3], quat.from_matrix(target[:3, :3]))
        ctl = Controller(chain, segments, ref, ControllerConfig(task=task,
                                                                min_manipulability=0.0))
        for k in range(150):
            u, _rec = ctl.step(q, None, k * 0.002, 0.002)
            q = q + u * 0.002
            assert np.all(q > lo) and np.all(q < hi), f"run {run} step {k}"
        worst = min(worst, float(np.min(np.minimum(q - lo, hi - q) / (hi - lo))))
    assert worst > 0


def test_weight_alone_keeps_joints_off_limits(chain, segments):
    """Without the position guard, W(θ) (3.11) alone keeps joints inside in reachable tasks."""
    rng = np.random.default_rng(11)
    lo, hi = chain.lower, chain.upper
    near = 0
    for _ in range(40):
        q = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
        i = rng.integers(chain.n)
        q_goal = q.copy()
        q_goal[i] = hi[i] - 1e-3 if rng.random() < 0.5 else lo[i] + 1e-3  # a goal at a limit
        p_goal = chain.fk_jacobian(q_goal)[0][:3, 3]
        ctl = Controller(chain, segments, Regulation(p_goal), ControllerConfig(
            task="position", min_manipulability=0.0), Terms(position_guard=False))
        for k in range(250):
            u, rec = ctl.step(q, None, k * 0.002, 0.002)
            q = q + u * 0.002
            assert np.all(q > lo) and np.all(q < hi)
            near += bool(rec.status & int(Status.NEAR_JOINT_LIMIT))
    assert near > 0


def test_nan_and_inf_stop_the_run_with_a_report(chain, segments, q0):
    ctl = _ctl(chain, segments, Regulation(P0))
    bad = q0.copy()
    bad[3] = np.nan
    u, rec = ctl.step(bad, None, 0.5, 0.002)
    assert np.all(u == 0) and rec.status & int(Status.INVALID_VALUE)
    assert "joint angles" in rec.message and "0.5" in rec.message
    u, rec = ctl.step(q0, None, 0.502, 0.002)  # latched
    assert np.all(u == 0) and rec.status & int(Status.INVALID_VALUE)
    ctl.reset()
    u, rec = ctl.step(q0, None, 0.504, 0.002)
    assert rec.status & int(Status.INVALID_VALUE) == 0
    u, rec = ctl.step(q0, np.array([[1.0, 0.0, np.inf]]), 0.506, 0.002)
    assert np.all(u == 0) and "obstacle point" in rec.message

    class BadReference(Regulation):
        def setpoint(self, tau, p, q, t):
            sp = super().setpoint(tau, p, q, t)
            return type(sp)(np.array([np.nan, 0.0, 0.0]), sp.pd_dot, sp.q_d, sp.w_d)

    ctl = _ctl(chain, segments, BadReference(P0))
    u, rec = ctl.step(q0, None, 0.0, 0.002)
    assert np.all(u == 0) and "task velocity" in rec.message
    assert ctl.stopped == Status.INVALID_VALUE


def test_manipulability_stop(chain, segments, q0, integrate):
    ctl = _ctl(chain, segments, Regulation(P0), "pose", min_manipulability=1.0)
    u, rec = ctl.step(q0, None, 0.0, 0.002)
    assert np.all(u == 0) and rec.status & int(Status.SINGULAR_STOP)
    assert "manipulability" in rec.message
    # a goal out of reach stretches the arm toward a singularity: the run stops
    far = P0 + np.array([1.5, 1.5, 0.5])
    ctl = _ctl(chain, segments, Regulation(far), "position", min_manipulability=0.02)
    _q, recs = integrate(ctl, q0, 1500, 0.002)
    stops = [k for k, r in enumerate(recs) if r.status & int(Status.SINGULAR_STOP)]
    assert stops, "expected a singular stop"
    k = stops[0]
    assert recs[k].manipulability < 0.02 <= recs[k - 1].manipulability
    assert all(np.all(r.u == 0) for r in recs[k:])


def test_terms_switch_off(chain, segments, q0, rng):
    P = P0 + rng.normal(0, 0.2, (50, 3))
    on = _ctl(chain, segments, Regulation(P0), "pose").step(q0, P, 0.0, 0.002)[1]
    assert np.linalg.norm(on.sigma) > 0 and np.linalg.norm(on.f_r) > 0
    off = _ctl(chain, segments, Regulation(P0), "pose", Terms.no_avoidance()).step(
        q0, P, 0.0, 0.002)[1]
    assert np.all(off.sigma == 0) and np.all(off.f_r == 0) and np.all(off.u_null == 0)
    assert off.eta_min == pytest.approx(on.eta_min)  # distances are still measured
    nw = _ctl(chain, segments, Regulation(P0), "pose", Terms(joint_limits=False)).step(
        q0, P, 0.0, 0.002)[1]
    assert np.all(nw.w_diag == 1.0)


def test_deterministic(chain, segments, q0, rng, integrate):
    P = P0 + rng.normal(0, 0.3, (300, 3))
    outs = []
    for _ in range(2):
        ctl = _ctl(chain, segments, Regulation(P0 + 0.02), "pose")
        q, recs = integrate(ctl, q0, 50, 0.002, P)
        outs.append(np.concatenate([q, recs[-1].u]).tobytes())
    assert outs[0] == outs[1]


def test_input_errors(chain, segments, q0):
    ctl = _ctl(chain, segments, Regulation(P0))
    with pytest.raises(ControlInputError, match="expected 8 joint values"):
        ctl.step(q0[:5], None, 0.0, 0.002)
    with pytest.raises(ControlInputError, match=r"\(N, 3\)"):
        ctl.step(q0, np.zeros((4, 2)), 0.0, 0.002)
    with pytest.raises(ControlInputError, match="dt"):
        ctl.step(q0, None, 0.0, 0.0)
    with pytest.raises(ControlInputError, match="mode"):
        Controller(chain, segments, Regulation(P0), ControllerConfig(), None).links.__class__(
            chain, segments, 0.6, 0.05, "all")
