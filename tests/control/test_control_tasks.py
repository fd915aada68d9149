"""Task references: regulation, waypoints, circle, sampled path, the pausing clock."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.control import ControlInputError
from hri_tools.control.tasks import (
    Circle,
    Regulation,
    SampledPath,
    TrackingSwitch,
    Waypoints,
    orientation_velocity,
    position_error,
    position_velocity,
)

Q = np.array([1.0, 0, 0, 0])


def test_position_and_orientation_laws():
    e = position_error([1.0, 2.0, 3.0], [0.5, 2.0, 2.0])
    assert np.allclose(e, [0.5, 0.0, 1.0])  # (3.12)
    assert np.allclose(position_velocity(e, [0.1, 0, 0], 50.0), [25.1, 0, 50])  # (3.14)
    assert np.allclose(position_velocity(e, np.zeros(3), 50.0, [0, 0, 1]), [25, 0, 51])  # (3.51)
    K = np.diag([1.0, 2.0, 3.0])
    assert np.allclose(position_velocity(e, np.zeros(3), K), [0.5, 0, 3])
    assert np.allclose(orientation_velocity([0.1, 0, 0], [0, 0, 1], 0.05), [0.005, 0, 1])


def test_circle_derivative_and_geometry():
    c = Circle([0.8, 0.6, 1.3], 0.1, [1.0, 0.0, 0.0], period=8.0, phase=0.3)
    h = 1e-6
    for tau in np.linspace(0, 16, 37):
        p, v = c.point(tau)
        assert np.linalg.norm(p - c.center) == pytest.approx(0.1)
        assert (p - c.center) @ c.normal == pytest.approx(0.0, abs=1e-15)
        fd = (c.point(tau + h)[0] - c.point(tau - h)[0]) / (2 * h)
        assert np.allclose(v, fd, atol=1e-8)
    assert np.allclose(c.point(0.0)[0], c.point(8.0)[0])
    assert np.linalg.norm(c.point(1.0)[1]) == pytest.approx(2 * np.pi * 0.1 / 8.0)
    laps = Circle([0, 0, 0], 1.0, [0, 0, 1], 2.0, laps=1.0)
    assert np.allclose(laps.point(5.0)[1], 0) and np.allclose(laps.point(5.0)[0], [1, 0, 0])
    laps.setpoint(2.0, np.zeros(3), Q, 0.0)
    assert laps.done
    with pytest.raises(ControlInputError):
        Circle([0, 0, 0], 1.0, [0, 0, 1], 2.0, axis=[0, 0, 2])
    with pytest.raises(ControlInputError):
        Circle([0, 0, 0], -1.0, [0, 0, 1], 2.0)


@pytest.mark.parametrize("with_velocities", [False, True])
def test_sampled_path(rng, with_velocities):
    t = np.linspace(0, 2, 21)
    P = np.stack([np.sin(t), np.cos(t), t**2], axis=1)
    V = np.stack([np.cos(t), -np.sin(t), 2 * t], axis=1) if with_velocities else None
    path = SampledPath(t, P, V)
    for k in range(len(t)):
        assert np.allclose(path.point(t[k] + 1e-12)[0], P[k], atol=1e-9)
    h = 1e-7
    for tau in rng.uniform(0.01, 1.99, 40):
        p, v = path.point(tau)
        fd = (path.point(tau + h)[0] - path.point(tau - h)[0]) / (2 * h)
        if np.isclose(tau, t, atol=2 * h).any():
            continue
        assert np.allclose(v, fd, atol=1e-5)
        if with_velocities:
            assert np.allclose(p, [np.sin(tau), np.cos(tau), tau**2], atol=1e-4)
    assert np.allclose(path.point(5.0)[1], 0) and np.allclose(path.point(5.0)[0], P[-1])
    with pytest.raises(ControlInputError):
        SampledPath([0, 0], P[:2])


def test_waypoints_switch_within_tolerance():
    wp = Waypoints([[0, 0, 0], [1, 0, 0], [1, 1, 0]], tol=0.01)
    assert np.allclose(wp.setpoint(0, np.array([0.5, 0, 0]), Q, 0.0).p_d, [0, 0, 0])
    assert not wp.switched
    sp = wp.setpoint(0, np.array([0.005, 0, 0]), Q, 1.5)
    assert wp.switched and np.allclose(sp.p_d, [1, 0, 0]) and np.allclose(sp.pd_dot, 0)
    sp = wp.setpoint(0, np.array([0.995, 0.0, 0]), Q, 2.5)
    sp = wp.setpoint(0, np.array([1.0, 0.999, 0]), Q, 3.0)
    assert wp.done and np.allclose(sp.p_d, [1, 1, 0])
    assert [(e.index, e.t) for e in wp.reached] == [(0, 1.5), (1, 2.5), (2, 3.0)]
    wp.reset()
    assert wp.index == 0 and not wp.reached and not wp.done


def test_regulation_and_bad_inputs():
    sp = Regulation([1, 2, 3], [2, 0, 0, 0]).setpoint(0, np.zeros(3), Q, 0)
    assert np.allclose(sp.q_d, [1, 0, 0, 0]) and np.allclose(sp.pd_dot, 0)
    with pytest.raises(ControlInputError):
        Regulation([1, 2])
    with pytest.raises(ControlInputError):
        Waypoints(np.zeros((0, 3)))


def test_tracking_switch_pauses_the_clock():
    sw = TrackingSwitch(rho=0.6, hysteresis=0.0)
    dt = 0.01
    dists = [1.0] * 10 + [0.5] * 20 + [0.7] * 10
    taus = []
    for k, d in enumerate(dists):
        sw.update(d, k * dt)
        taus.append(sw.tau)
        sw.tick(dt)
    assert taus[9] == pytest.approx(0.09)
    assert taus[10] == taus[29] == pytest.approx(0.10)  # paused while within ρ
    assert taus[31] == pytest.approx(0.11)  # resumes from the same point
    assert [(e.regulating, round(e.t, 9)) for e in sw.switches] == [(True, 0.1), (False, 0.3)]
    hyst = TrackingSwitch(0.6, 0.05)
    hyst.update(0.5, 0.0)
    assert hyst.update(0.62, 0.1)  # still within ρ + hysteresis
    assert not hyst.update(0.66, 0.2)


def test_setpoint_kernel_leaves_a_possible_waypoint_switch_to_python():
    from hri_tools.control.tasks.setpoint_kernel import setpoint_kernel

    wp = Waypoints(np.array([[0.5, 0.0, 1.0], [0.5, 0.2, 1.0]]), tol=0.01)
    ref = wp.compiled()
    p_d, v = np.empty(3), np.empty(3)
    far = np.array([0.5, 0.0, 1.1])
    assert setpoint_kernel(ref.kind, ref.values, ref.points, ref.index, ref.done, 0.0, 0.0, far,
                           p_d, v)
    np.testing.assert_array_equal(p_d, wp.points[0])
    assert not v.any()
    near = np.array([0.5, 0.0, 1.0 + 0.01 * (1 + 1e-12)])  # not reached, but within the margin
    assert not setpoint_kernel(ref.kind, ref.values, ref.points, ref.index, ref.done, 0.0, 0.0,
                               near, p_d, v)
    c = Circle([0.0, 0.0, 1.0], 0.1, [1.0, 0.0, 0.0], 4.0, laps=1.0)
    ref = c.compiled()
    for tau in (0.0, 1.3, 4.0, 5.0):  # the last two: after the lap, held
        assert setpoint_kernel(ref.kind, ref.values, ref.points, ref.index, ref.done, tau, 0.0,
                               far, p_d, v)
        p, pv = c.point(tau)
        np.testing.assert_array_equal(p_d, p)
        np.testing.assert_array_equal(v, pv)
    assert not pv.any()


def test_switch_mode_has_the_hysteresis_of_3_4():
    from hri_tools.control.tasks.obstacle_switch import switch_mode

    assert switch_mode(False, 0.19, 0.2, 0.05) and not switch_mode(False, 0.2, 0.2, 0.05)
    assert switch_mode(True, 0.24, 0.2, 0.05) and not switch_mode(True, 0.25, 0.2, 0.05)
    assert not switch_mode(False, float("nan"), 0.2, 0.0)
    assert switch_mode(True, float("nan"), 0.2, 0.0)  # no evidence: stays regulating


def test_waypoints_hold_each_reached_one_then_move_on():
    """With ``hold`` the reached waypoint stays the setpoint for hold s (the event at
    the reach), then the next; the compiled kernel regulates it meanwhile and leaves
    the end of the hold to Python."""
    from hri_tools.control.tasks.setpoint_kernel import setpoint_kernel

    pts = np.array([[0.5, 0.0, 1.0], [0.5, 0.2, 1.0], [0.5, 0.2, 0.8]])
    wp = Waypoints(pts, tol=0.01, hold=2.0)
    q = np.array([1.0, 0.0, 0.0, 0.0])
    assert np.array_equal(wp.setpoint(0.0, pts[0], q, 1.0).p_d, pts[0])  # reached at t = 1
    assert wp.switched and wp.reached[0].t == 1.0 and wp.index == 0
    ref = wp.compiled()
    p_d, v = np.empty(3), np.empty(3)
    assert setpoint_kernel(ref.kind, ref.values, ref.points, ref.index, ref.done, 0.0, 2.9,
                           pts[0], p_d, v)  # within the tolerance but holding: compiled
    np.testing.assert_array_equal(p_d, pts[0])
    assert not setpoint_kernel(ref.kind, ref.values, ref.points, ref.index, ref.done, 0.0, 3.0,
                               pts[0], p_d, v)  # the hold ends: Python
    assert np.array_equal(wp.setpoint(0.0, pts[0], q, 2.9).p_d, pts[0]) and not wp.switched
    assert np.array_equal(wp.setpoint(0.0, pts[0], q, 3.0).p_d, pts[1])
    wp.setpoint(0.0, pts[1], q, 4.0)
    wp.setpoint(0.0, pts[1], q, 6.0)
    wp.setpoint(0.0, pts[2], q, 7.0)  # the last: reached, done, no hold
    assert wp.done and [e.t for e in wp.reached] == [1.0, 4.0, 7.0]
    with pytest.raises(ControlInputError, match="hold"):
        Waypoints(pts, hold=-1.0)
