"""The compiled cycle (hri_tools.control.fused) against a cycle written with the
public per-equation functions; the quaternion twins against hri_tools.geometry;
the record rows."""

from __future__ import annotations

import cProfile
import math
import pickle
import pstats

import numpy as np
import pytest

from hri_tools.config import ControllerConfig
from hri_tools.control import (
    Circle,
    Controller,
    JointLimitWeight,
    LinkSegments,
    Regulation,
    Terms,
    TrackingSwitch,
    Waypoints,
    change_direction,
    control_law,
    manipulability,
    orientation_velocity,
    position_error,
    position_scale,
    position_velocity,
    stack,
    velocity_scale,
)
from hri_tools.control.ee_repulsion import ee_repulsion  # the function, not the module
from hri_tools.control.joint_limit_weight import near_limit
from hri_tools.control.quaternion_kernels import quat_from_rotation, quat_orientation_error
from hri_tools.control.record import FIELDS, CycleRecord
from hri_tools.control.status import Status
from hri_tools.geometry import quaternion as quat

P0 = np.array([0.816, 0.656, 1.337])


class ReferenceCycle:
    """One control cycle written with the public function of each equation, in
    NumPy (what Controller.step computed before it was compiled)."""

    def __init__(self, chain, segments, reference, config: ControllerConfig, terms: Terms):
        self.chain, self.c, self.terms, self.ref = chain, config, terms, reference
        self.m = 6 if config.task == "pose" else 3
        self.links = LinkSegments(chain, segments, config.eta_lim, config.k_lo,
                                  config.obstacles)
        self.weight = JointLimitWeight(chain.lower, chain.upper)
        self.switch = TrackingSwitch(config.rho, config.switch_hysteresis)
        self.f_prev = None
        self.q_hold = None

    def step(self, th, P, t, dt) -> dict:
        c, terms, ch = self.c, self.terms, self.chain
        status = 0
        frames = ch.frames(th)
        T = ch.link_pose(th, ch.tip, frames)
        p = T[:3, 3].copy()
        J6 = ch.jacobian_at(th, ch.tip, p, frames)
        q_now = quat.from_matrix(T[:3, :3])
        J = J6 if self.m == 6 else J6[:3]
        if self.q_hold is None:
            self.q_hold = q_now
        ee = ee_repulsion(p, P, c.v_max, c.rho, c.b)  # (3.47)-(3.50)
        links = self.links.repulsion(th, P, frames)  # (3.44)-(3.46), σ
        status |= int(Status.EE_OBSTACLE) if ee.d_min < c.rho else 0
        status |= int(Status.LINK_OBSTACLE) if links.active else 0
        regulating = False
        if self.ref.tracking and terms.task_switch:
            regulating = self.switch.update(ee.d_min, t)
        sp = self.ref.setpoint(self.switch.tau, p, q_now, t)
        if getattr(self.ref, "switched", False):
            status |= int(Status.WAYPOINT_REACHED)
        pd_dot, w_d = sp.pd_dot, sp.w_d
        if regulating:
            status |= int(Status.REGULATING)
            pd_dot, w_d = np.zeros(3), None
        e_p = position_error(sp.p_d, p)  # (3.12)
        f_r = ee.f_r if terms.ee_repulsion else np.zeros(3)
        fdot_r = np.zeros(3) if self.f_prev is None else (f_r - self.f_prev) / dt
        self.f_prev = f_r
        f_mod, beta, gamma = f_r, math.nan, math.nan
        if terms.ee_repulsion and terms.direction_change:  # Algorithm I
            dc = change_direction(f_r, fdot_r, c.fdot_r_max, c.c)
            f_mod, beta, gamma = dc.f_r_mod, dc.beta, dc.gamma
            status |= int(Status.DIRECTION_CHANGED) if dc.modified else 0
        v_p = position_velocity(e_p, pd_dot, c.k_p, f_mod)  # (3.51)
        q_d = sp.q_d if sp.q_d is not None else self.q_hold
        if self.m == 6:
            e_o = quat.orientation_error(q_d, q_now)  # (3.17)
            v_o = orientation_velocity(e_o, w_d, c.k_o)  # (3.18)
            v = np.concatenate((v_p, v_o))
        else:
            e_o = v_o = np.zeros(3)
            v = v_p
        if near_limit(th, ch.lower, ch.upper, c.near_limit_margin):
            status |= int(Status.NEAR_JOINT_LIMIT)
        w = manipulability(np.ascontiguousarray(J))  # (3.39)
        w_diag = self.weight.update(th) if terms.joint_limits else np.ones(ch.n)  # (3.11)
        sigma = links.sigma if terms.link_repulsion else np.zeros(ch.n)
        out = dict(theta=th, p=p, quat=q_now, p_d=sp.p_d, pd_dot=pd_dot, q_d=q_d, e_p=e_p,
                   e_o=e_o, v_p=v_p, v_o=v_o, f_r=f_r, fdot_r=fdot_r, f_r_mod=f_mod,
                   beta=beta, gamma=gamma, d_ee=ee.d_min, eta=links.eta, sigma=sigma,
                   w_diag=w_diag, manipulability=w, tau=self.switch.tau,
                   regulating=regulating, t=t, dt=dt)
        assert w >= c.min_manipulability  # these runs stay clear of singularities
        u, u_task, u_null = control_law(J, v, 1.0 / w_diag,
                                        sigma if terms.link_repulsion else None,
                                        c.damping)  # (3.28)
        scale = 1.0
        if terms.position_guard:
            s = position_scale(th, u, dt, ch.lower, ch.upper)
            if s < 1.0:
                status |= int(Status.JOINT_BOUND)
                scale = s
        if terms.velocity_limits:
            s = velocity_scale(scale * u, ch.velocity)
            if s < 1.0:
                status |= int(Status.VELOCITY_SCALED)
                scale *= s
        if scale < 1.0:
            u = scale * u
        if self.ref.tracking:
            self.switch.tick(dt)
        return out | dict(u=u, u_task=u_task, u_null=u_null, scale=scale, status=status)


def _reference(kind: str):
    if kind == "circle":
        return Circle([0.816, 0.556, 1.337], 0.1, [1, 0, 0], 10.0, axis=[0, 1, 0])
    if kind == "waypoints":
        return Waypoints([[0.816, 0.406, 1.337], [0.816, 0.406, 1.137]])
    return Regulation(P0 + np.array([0.0, -0.05, 0.02]))


def _obstacles(t: float, cloud: np.ndarray) -> np.ndarray:
    """A point passing the EE, a static one, and a cloud approaching at 0.2 m/s."""
    moving = np.array([[1.0, 1.2 - 0.15 * t, 1.337], [0.15, 0.45, 1.05]])
    return np.vstack([moving, cloud - np.array([0.2 * t, 0.0, 0.0])])


CASES = [("pose", "nearest", "all", "circle"), ("pose", "sum", "all", "waypoints"),
         ("position", "nearest", "all", "regulation"), ("position", "sum", "none", "circle"),
         ("pose", "nearest", "no_limits", "regulation"),
         ("position", "nearest", "all", "waypoints")]


@pytest.mark.parametrize(("task", "mode", "terms_name", "ref_kind"), CASES)
def test_fused_cycle_equals_the_reference_functions(chain, segments, q0, rng, task, mode,
                                                    terms_name, ref_kind):
    """Each record field of Controller.step equals the per-equation functions to
    1e-12 over 400 cycles of a closed loop with moving obstacles (both are fed
    the same θ; the weight, ḟ_r, τ and waypoint states evolve in each)."""
    terms = {"all": Terms(), "none": Terms.no_avoidance(),
             "no_limits": Terms(joint_limits=False, velocity_limits=False)}[terms_name]
    cfg = ControllerConfig(task=task, obstacles=mode)
    fused = Controller(chain, segments, _reference(ref_kind), cfg, terms)
    ref = ReferenceCycle(chain, segments, _reference(ref_kind), cfg, terms)
    cloud = P0 + np.array([0.4, 0.0, 0.0]) + rng.normal(0.0, 0.1, (40, 3))
    q = q0.copy()
    seen = 0
    for k in range(400):
        t = k * 0.002
        P = _obstacles(t, cloud)
        u, rec = fused.step(q, P, t, 0.002)
        want = ref.step(q.copy(), P, t, 0.002)
        assert rec.status == want["status"], k
        assert rec.regulating == want["regulating"]
        for name, value in want.items():
            got = getattr(rec, name)
            if name in ("beta", "gamma"):  # acos near ±1 amplifies rounding: compare cosines
                got, value = math.cos(got), math.cos(value)
            np.testing.assert_allclose(got, value, rtol=0, atol=1e-12, err_msg=f"{name} @ {k}")
        np.testing.assert_array_equal(u, rec.u)
        seen |= rec.status
        q = q + u * 0.002
    if terms_name == "all":
        assert seen & int(Status.LINK_OBSTACLE) and seen & int(Status.EE_OBSTACLE)
        assert seen & int(Status.DIRECTION_CHANGED)
    if ref_kind == "circle" and terms.task_switch:
        assert seen & int(Status.REGULATING)


def test_no_array_crosses_back_from_numba(chain, segments, q0, rng):
    """Only scalars leave the compiled cycle: numba boxes every returned ndarray
    with a ``_numba_unpickle`` call for its type (16 per cycle before fusing)."""
    ctl = Controller(chain, segments, _reference("circle"), ControllerConfig(task="pose"))
    P = P0 + np.array([0.35, 0.0, 0.0]) + rng.normal(0.0, 0.08, (100, 3))
    q = q0.copy()
    ctl.step(q, P, 0.0, 0.002)
    prof = cProfile.Profile()
    prof.enable()
    for k in range(1, 51):
        u, _ = ctl.step(q, P, k * 0.002, 0.002)
        q = q + u * 0.002
    prof.disable()
    names = {fn for (_, _, fn) in pstats.Stats(prof).stats}
    assert "step" in names and "sense" in names and "act" in names
    assert "_numba_unpickle" not in names


def _random_rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    return quat.to_matrix(q / np.linalg.norm(q))


def test_quaternion_twins_agree_with_geometry_to_the_bit(rng):
    branches = set()
    out = np.empty(4)
    e = np.empty(3)
    for k in range(400):
        R = _random_rotation(rng)
        if k < 4:  # rotations by π about each axis and the identity: every branch
            R = np.diag([1.0, 1.0, 1.0]) if k == 0 else np.diag(
                [1.0 if i == k - 1 else -1.0 for i in range(3)])
        quat_from_rotation(R, out)
        want = quat.from_matrix(R)
        assert np.array_equal(out, want), k
        t = np.trace(R)
        branches.add(int(np.argmax([t, *(2 * np.diag(R) - t)])))
        q_d = quat.from_matrix(_random_rotation(rng)) * (1 if k % 2 else -1)
        quat_orientation_error(q_d, out, e)
        assert np.array_equal(e, quat.orientation_error(q_d, out)), k
    assert branches == {0, 1, 2, 3}


def test_records_are_read_only_rows_and_stack_by_field(chain, segments, q0):
    ctl = Controller(chain, segments, _reference("waypoints"), ControllerConfig(task="pose"))
    recs = [ctl.step(q0, np.array([[1.0, 0.6, 1.3]]), k * 0.002, 0.002)[1] for k in range(5)]
    r = recs[0]
    with pytest.raises(ValueError):
        r.u[0] = 1.0
    assert isinstance(r.status, int) and isinstance(r.regulating, bool)
    assert isinstance(r.waypoint, int) and isinstance(r.t, float)
    assert r.eta.shape == (len(ctl.links.names),) and r.theta.shape == (8,)
    assert set(r.as_dict()) == set(FIELDS)
    S = stack(recs)
    assert list(S) == list(FIELDS)
    assert S["theta"].shape == (5, 8) and S["quat"].shape == (5, 4)
    assert S["status"].dtype == np.int64 and S["regulating"].dtype == bool
    np.testing.assert_array_equal(S["t"], [k * 0.002 for k in range(5)])
    np.testing.assert_array_equal(S["u"][3], recs[3].u)
    assert stack([])["u"].shape == (0,)
    back = pickle.loads(pickle.dumps(r))
    np.testing.assert_array_equal(back.row, r.row)
    assert back.message == r.message and not back.row.flags.writeable


def test_record_log_stacks_single_records_and_blocks_in_order(chain, segments, q0):
    from hri_tools.control.record import RecordLog

    ctl = Controller(chain, segments, _reference("waypoints"), ControllerConfig(task="pose"))
    recs = [ctl.step(q0, np.array([[1.0, 0.6, 1.3]]), k * 0.002, 0.002)[1] for k in range(6)]
    log = RecordLog(ctl.layout)
    log.append(recs[0])
    log.extend(np.stack([r.row for r in recs[1:4]]))
    log.append(CycleRecord(recs[4].row.copy(), ctl.layout, "stopped here"))
    log.extend(recs[5].row.reshape(1, -1).copy())
    assert len(log) == 6
    S, R = log.stacked(), stack(recs)
    for name in FIELDS[:-1]:
        np.testing.assert_array_equal(S[name], R[name], err_msg=name)
        assert S[name].dtype == R[name].dtype
    assert list(S["message"]) == ["", "", "", "", "stopped here", ""]
    with pytest.raises(ValueError):
        log.extend(np.zeros((2, ctl.layout.size + 1)))
    assert RecordLog(ctl.layout).stacked()["u"].shape == (0,)
