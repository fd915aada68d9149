"""The controller: holds the state of every term and runs one cycle.

One cycle, inputs θ (n), obstacle points (N, 3) in the base frame, t, dt:

1. FK and the tip Jacobian (2.27); EE position p and orientation q (B.5-B.6).
2. Distances: EE to the nearest obstacle point; each link segment to its
   nearest point (3.44)-(3.46).
3. Task switch (§3.4): a tracking reference is paused while d_EE < ρ.
4. Setpoint; e_p (3.12); f_r (3.50), ḟ_r by a backward difference, Algorithm
   I; v_p = K_p e_p + ṗ_d + f_r (3.51); for a pose task e_o (3.17), v_o (3.18).
5. Manipulability stop (3.39): w < threshold → u = 0, latched.
6. W(θ) (3.11), σ (link repulsion), u = J_w† v + (I − J_w† J) W⁻¹ σ (3.28).
7. Safety: NaN/inf → u = 0, latched; scale the whole u to the position and
   velocity limits. A :class:`Status` set per cycle.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.config import Config, ControllerConfig, Segment
from hri_tools.control.direction_change import change_direction
from hri_tools.control.ee_repulsion import ee_repulsion_t
from hri_tools.control.errors import ControlInputError
from hri_tools.control.joint_limit_weight import JointLimitWeight, near_limit
from hri_tools.control.law import Terms, control_law
from hri_tools.control.link_repulsion import LinkSegments
from hri_tools.control.record import CycleRecord
from hri_tools.control.safety import (
    first_non_finite,
    manipulability,
    position_scale,
    velocity_scale,
)
from hri_tools.control.status import Status
from hri_tools.control.tasks.base import Reference
from hri_tools.control.tasks.obstacle_switch import TrackingSwitch
from hri_tools.control.tasks.orientation import orientation_error, orientation_velocity
from hri_tools.control.tasks.position import position_error, position_velocity
from hri_tools.geometry import quaternion as quat_mod
from hri_tools.robot.chain import Chain
from hri_tools.robot.model import RobotModel

Array = NDArray[np.float64]

_EE_OBSTACLE = int(Status.EE_OBSTACLE)
_LINK_OBSTACLE = int(Status.LINK_OBSTACLE)
_WAYPOINT_REACHED = int(Status.WAYPOINT_REACHED)
_REGULATING = int(Status.REGULATING)
_DIRECTION_CHANGED = int(Status.DIRECTION_CHANGED)
_NEAR_JOINT_LIMIT = int(Status.NEAR_JOINT_LIMIT)
_SINGULAR_STOP = int(Status.SINGULAR_STOP)
_INVALID_VALUE = int(Status.INVALID_VALUE)
_JOINT_BOUND = int(Status.JOINT_BOUND)
_VELOCITY_SCALED = int(Status.VELOCITY_SCALED)

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)


@dataclass(frozen=True)
class ControllerOptions:
    """Safety and switching parameters; by default taken from the
    ``controller`` config keys of the same names.

    ``velocity_limit_scale``: fraction of the URDF joint velocity limits u may
    reach; ``near_limit_margin``: a joint closer to a limit than this fraction
    of its half-range sets NEAR_JOINT_LIMIT; ``switch_hysteresis``: tracking
    resumes when d_EE ≥ ρ + this (m).
    """

    velocity_limit_scale: float = 1.0
    near_limit_margin: float = 0.1
    switch_hysteresis: float = 0.0


class Controller:
    """The kinematic controller of the method spec §2-3 on one chain.

    ``segments``: the robot's segments table (link radii), usually
    ``config.robot.segments``; ``reference``: the task. Parameters come from
    ``config`` (defaults: §3.5); ``terms`` turns terms off.
    """

    def __init__(self, chain: Chain, segments: Mapping[str, Segment], reference: Reference,
                 config: ControllerConfig | None = None, terms: Terms | None = None,
                 options: ControllerOptions | None = None) -> None:
        self.chain = chain
        self.config = config if config is not None else ControllerConfig()
        self.terms = terms if terms is not None else Terms()
        if options is None:
            cc = config if config is not None else ControllerConfig()
            options = ControllerOptions(cc.velocity_limit_scale, cc.near_limit_margin,
                                        cc.switch_hysteresis)
        self.options = options
        if not self.options.velocity_limit_scale > 0:
            raise ControlInputError("controller: velocity_limit_scale must be > 0")
        c = self.config
        self.reference = reference
        self.m = 6 if c.task == "pose" else 3
        self.links = LinkSegments(chain, segments, c.eta_lim, c.k_lo, c.obstacles)
        self.weight = JointLimitWeight(chain.lower, chain.upper)
        self.switch = TrackingSwitch(c.rho, self.options.switch_hysteresis)
        self.v_limit = chain.velocity * self.options.velocity_limit_scale
        self.reset()

    @classmethod
    def from_config(cls, config: Config, reference: Reference, robot: RobotModel | None = None,
                    terms: Terms | None = None,
                    options: ControllerOptions | None = None) -> Controller:
        """A controller on ``config.robot.controlled_chain`` with ``config.controller``."""
        from hri_tools.robot.model import load_robot

        robot = robot if robot is not None else load_robot(config.robot)
        return cls(robot.chain(config.robot.controlled_chain), config.robot.segments,
                   reference, config.controller, terms, options)

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget every state: W's previous gradient, ḟ_r, τ, the stop latch, q_d hold."""
        self.weight.reset()
        self.switch.reset()
        self.reference.reset()
        self._f_r_prev: Array | None = None
        self._q_hold: Array | None = None
        self.stopped: Status = Status.OK
        self.stop_message = ""

    @property
    def switches(self) -> list:
        """The tracking/regulation switch events so far."""
        return self.switch.switches

    # ------------------------------------------------------------------ inputs
    def _inputs(self, theta: ArrayLike, obstacles: ArrayLike | None,
                dt: float) -> tuple[Array, Array]:
        th = np.asarray(theta, dtype=float).reshape(-1)
        if th.shape[0] != self.chain.n:
            raise ControlInputError(f"controller: expected {self.chain.n} joint values for "
                                    f"chain {self.chain.name}, got {th.shape[0]}")
        if obstacles is None:
            P = np.zeros((0, 3))
        else:
            P = np.asarray(obstacles, dtype=float)
            if P.ndim == 1 and P.size == 0:
                P = P.reshape(0, 3)
            if P.ndim != 2 or P.shape[1] != 3:
                raise ControlInputError(f"controller: obstacle points must be (N, 3), got "
                                        f"shape {P.shape}")
        if not (dt > 0 and math.isfinite(dt)):
            raise ControlInputError(f"controller: dt must be > 0, got {dt!r}")
        return th, P

    def _stopped_record(self, th: Array, t: float, dt: float, status: Status,
                        message: str, nk: int) -> CycleRecord:
        n = self.chain.n
        z = np.zeros(n)
        nan3 = np.full(3, np.nan)
        return CycleRecord(
            t=t, dt=dt, tau=self.switch.tau, status=int(status), regulating=False,
            waypoint=int(getattr(self.reference, "index", -1)), theta=th.copy(), p=nan3,
            quat=np.full(4, np.nan), p_d=nan3, pd_dot=nan3, q_d=np.full(4, np.nan), e_p=nan3,
            e_o=nan3, v_p=nan3, v_o=nan3, f_r=nan3, fdot_r=nan3, f_r_mod=nan3,
            beta=math.nan, gamma=math.nan, d_ee=math.nan, eta=np.full(nk, np.nan), sigma=z,
            w_diag=np.ones(n), u_task=z, u_null=z, u=z, manipulability=math.nan, scale=0.0,
            message=message)

    def _stop(self, flag: Status, message: str) -> None:
        if not self.stopped:
            self.stopped = flag
            self.stop_message = message

    # ------------------------------------------------------------------ cycle
    def step(self, theta: ArrayLike, obstacles: ArrayLike | None, t: float,
             dt: float) -> tuple[Array, CycleRecord]:
        """One control cycle: joint velocities u (n) and the cycle's record."""
        th, P = self._inputs(theta, obstacles, dt)
        n = self.chain.n
        nk = len(self.links.names)
        if self.stopped:
            return np.zeros(n), self._stopped_record(th, t, dt, self.stopped,
                                                     self.stop_message, nk)
        if not math.isfinite(float(th.sum())):
            self._stop(Status.INVALID_VALUE,
                       f"non-finite value in the joint angles θ at t = {t:.6g} s: stopped")
            return np.zeros(n), self._stopped_record(th, t, dt, self.stopped,
                                                     self.stop_message, nk)
        c, terms = self.config, self.terms
        status = 0
        # 1. kinematics
        frames = self.chain.frames(th)
        T = self.chain.link_pose(th, self.chain.tip, frames)
        p = T[:3, 3].copy()
        J6 = self.chain.jacobian_at(th, self.chain.tip, p, frames)
        quat = quat_mod.from_matrix(T[:3, :3])
        J = J6 if self.m == 6 else J6[:3]
        if self._q_hold is None:
            self._q_hold = quat

        # 2. distances (always, for the record) and the EE field
        Pt = np.ascontiguousarray(P.T)
        ee = ee_repulsion_t(p, Pt, c.v_max, c.rho, c.b)
        if ee.n_invalid:
            self._stop(Status.INVALID_VALUE, f"non-finite value in {ee.n_invalid} obstacle "
                       f"point(s) at t = {t:.6g} s: stopped")
            return np.zeros(n), self._stopped_record(th, t, dt, self.stopped,
                                                     self.stop_message, nk)
        links = self.links.repulsion_t(th, Pt, frames)
        if ee.d_min < c.rho:
            status |= _EE_OBSTACLE
        if links.active:
            status |= _LINK_OBSTACLE

        # 3. task switch (§3.4)
        regulating = False
        if self.reference.tracking and terms.task_switch:
            regulating = self.switch.update(ee.d_min, t)
        sp = self.reference.setpoint(self.switch.tau, p, quat, t)
        if getattr(self.reference, "switched", False):
            status |= _WAYPOINT_REACHED
        pd_dot, w_d = sp.pd_dot, sp.w_d
        if regulating:
            status |= _REGULATING
            pd_dot, w_d = _ZERO3, None

        # 4. task velocities (3.12)-(3.18), (3.51), Algorithm I
        e_p = position_error(sp.p_d, p)
        f_r = ee.f_r if terms.ee_repulsion else np.zeros(3)
        fdot_r = np.zeros(3) if self._f_r_prev is None else (f_r - self._f_r_prev) / dt
        self._f_r_prev = f_r
        f_r_mod, beta, gamma = f_r, math.nan, math.nan
        if terms.ee_repulsion and terms.direction_change:
            dc = change_direction(f_r, fdot_r, c.fdot_r_max, c.c)
            f_r_mod, beta, gamma = dc.f_r_mod, dc.beta, dc.gamma
            if dc.modified:
                status |= _DIRECTION_CHANGED
        v_p = position_velocity(e_p, pd_dot, c.k_p, f_r_mod)
        q_d = sp.q_d if sp.q_d is not None else self._q_hold
        if self.m == 6:
            e_o = orientation_error(q_d, quat)
            v_o = orientation_velocity(e_o, w_d, c.k_o)
            v = np.concatenate((v_p, v_o))
        else:
            e_o = v_o = np.zeros(3)
            v = v_p

        if near_limit(th, self.chain.lower, self.chain.upper, self.options.near_limit_margin):
            status |= _NEAR_JOINT_LIMIT

        # 5. manipulability stop (3.39)
        w = manipulability(J)
        w_diag = self.weight.update(th) if terms.joint_limits else np.ones(n)
        sigma = links.sigma if terms.link_repulsion else np.zeros(n)
        zero_n = np.zeros(n)
        rec = dict(t=t, dt=dt, tau=self.switch.tau, regulating=regulating,
                   waypoint=int(getattr(self.reference, "index", -1)), theta=th.copy(), p=p,
                   quat=quat, p_d=np.array(sp.p_d, dtype=float), pd_dot=np.array(pd_dot),
                   q_d=q_d, e_p=e_p, e_o=e_o, v_p=v_p, v_o=v_o, f_r=f_r, fdot_r=fdot_r,
                   f_r_mod=f_r_mod, beta=beta, gamma=gamma, d_ee=ee.d_min, eta=links.eta,
                   sigma=sigma, w_diag=w_diag, manipulability=w)
        if w < c.min_manipulability:
            msg = (f"manipulability w = {w:.3g} below {c.min_manipulability:.3g} at "
                   f"t = {t:.6g} s: stopped")
            self._stop(Status.SINGULAR_STOP, msg)
            return zero_n, CycleRecord(status=int(status | _SINGULAR_STOP),
                                       u_task=zero_n, u_null=zero_n, u=zero_n, scale=0.0,
                                       message=msg, **rec)

        # 6. the law (3.28)
        w_inv = 1.0 / w_diag  # W_ii ≥ 1, or inf (frozen joint) → 0
        u, u_task, u_null = control_law(J, v, w_inv, sigma if terms.link_repulsion else None,
                                        c.damping)
        if not math.isfinite(float(u.sum())):
            bad = first_non_finite({"task velocity v": v, "link repulsion σ": sigma,
                                    "joint-limit weight W⁻¹": w_inv,
                                    "task term J_w† v": u_task,
                                    "null-space term": u_null}) or "control u"
            msg = f"non-finite value in the {bad} at t = {t:.6g} s: stopped"
            self._stop(Status.INVALID_VALUE, msg)
            return zero_n, CycleRecord(status=int(status | _INVALID_VALUE),
                                       u_task=u_task, u_null=u_null, u=zero_n,
                                       scale=0.0, message=msg, **rec)

        # 7. scale the whole u
        scale = 1.0
        if terms.position_guard:
            s = position_scale(th, u, dt, self.chain.lower, self.chain.upper)
            if s < 1.0:
                status |= _JOINT_BOUND
                scale = s
        if terms.velocity_limits:
            s = velocity_scale(scale * u, self.v_limit)
            if s < 1.0:
                status |= _VELOCITY_SCALED
                scale *= s
        if scale < 1.0:
            u = scale * u
        if self.reference.tracking:
            self.switch.tick(dt)
        return u, CycleRecord(status=int(status), u_task=u_task, u_null=u_null, u=u,
                              scale=scale, message="", **rec)
