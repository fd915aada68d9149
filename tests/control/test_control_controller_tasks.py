"""Tasks in the closed loop: waypoints, circle tracking with the §3.4 switch, Algorithm I."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.config import ControllerConfig
from hri_tools.control import Circle, Controller, Status, Terms, Waypoints


def test_waypoints_are_reached_in_order(chain, segments, q0, p0, integrate):
    corners = p0 + np.array([[0.0, 0.1, 0.0], [0.0, 0.1, -0.1], [0.0, 0.0, -0.1],
                             [0.0, 0.0, 0.0]])
    ref = Waypoints(corners, tol=0.002)
    ctl = Controller(chain, segments, ref, ControllerConfig(task="pose"))
    _, recs = integrate(ctl, q0, 1000, 0.002)
    assert ref.done
    assert [e.index for e in ref.reached] == [0, 1, 2, 3]
    times = [e.t for e in ref.reached]
    assert np.all(np.diff(times) > 0)
    flagged = [r.t for r in recs if r.status & int(Status.WAYPOINT_REACHED)]
    assert flagged == times
    assert np.linalg.norm(recs[-1].e_p) < 1e-6


def test_circle_tracking_pauses_while_an_obstacle_is_near(chain, segments, q0, p0, integrate):
    """§3.4: within ρ of the EE, tracking becomes regulation of the current
    reference (τ paused, ṗ_d = 0); it resumes from the same point afterwards."""
    center = p0 - np.array([0.0, 0.1, 0.0])
    circle = Circle(center, 0.1, [1.0, 0.0, 0.0], period=4.0, axis=[0.0, 1.0, 0.0])
    assert np.allclose(circle.point(0.0)[0], p0)
    cfg = ControllerConfig(task="position")
    ctl = Controller(chain, segments, circle, cfg, Terms(ee_repulsion=False))
    far = np.array([[3.0, 3.0, 3.0]])
    near = p0[None] + np.array([[0.5, 0.0, 0.0]])  # within ρ = 0.6 of the EE

    def obstacles(t):
        return near if 1.0 <= t < 1.5 else far

    dt = 0.002
    _, recs = integrate(ctl, q0, 1500, dt, obstacles)
    sw = ctl.switches
    assert [s.regulating for s in sw] == [True, False]
    assert sw[0].t == pytest.approx(1.0) and sw[1].t == pytest.approx(1.5)
    paused = [r for r in recs if r.regulating]
    assert len(paused) == 250
    assert all(r.tau == paused[0].tau for r in paused)
    assert all(np.all(r.pd_dot == 0) for r in paused)
    assert all(np.array_equal(r.p_d, paused[0].p_d) for r in paused)
    after = [r for r in recs if r.t >= 1.5]
    assert after[0].tau == pytest.approx(paused[0].tau)  # resumes from the same point
    assert recs[-1].tau == pytest.approx((1499 - 250) * dt, abs=1e-9)
    assert all(r.status & int(Status.REGULATING) for r in paused)
    assert np.linalg.norm(recs[-1].e_p) < 0.01  # tracked again


def test_no_switch_when_the_term_is_off(chain, segments, q0, p0, integrate):
    circle = Circle(p0 - [0.0, 0.1, 0.0], 0.1, [1.0, 0, 0], 4.0, axis=[0, 1.0, 0])
    ctl = Controller(chain, segments, circle, ControllerConfig(task="position"),
                     Terms(task_switch=False, ee_repulsion=False))
    _, recs = integrate(ctl, q0, 100, 0.002, p0[None] + [[0.3, 0, 0]])
    assert not ctl.switches and recs[-1].tau == pytest.approx(99 * 0.002)


def test_fast_obstacle_turns_the_repulsion(chain, segments, q0, p0, integrate):
    """An obstacle rushing at the EE: ḟ_r grows along f_r, Algorithm I turns f_r
    toward the normal of ḟ_r (DIRECTION_CHANGED), within ρ."""
    ctl = Controller(chain, segments, Waypoints(p0[None]), ControllerConfig(task="position"))
    start = p0 + np.array([0.59, 0.05, 0.0])
    vel = np.array([-2.0, 0.0, 0.0])

    def obstacles(t):
        return (start + vel * t)[None]

    _, recs = integrate(ctl, q0, 100, 0.002, obstacles)
    turned = [r for r in recs if r.status & int(Status.DIRECTION_CHANGED)]
    assert turned
    big = [r for r in turned if np.linalg.norm(r.fdot_r) > 1.0]  # ≥ ḟ_r,max
    assert big
    for r in big:
        s = r.fdot_r / np.linalg.norm(r.fdot_r)
        m = r.f_r_mod / np.linalg.norm(r.f_r_mod)
        assert abs(np.degrees(np.arccos(np.clip(s @ m, -1, 1))) - 90) < 0.1
        assert np.linalg.norm(r.f_r_mod) == pytest.approx(np.linalg.norm(r.f_r))
