"""The controller: holds the state of every term and runs one cycle.

One cycle, inputs θ (n), obstacle points (N, 3) in the base frame, t, dt:

1. FK and the tip Jacobian (2.27); EE position p and orientation q (B.5-B.6).
2. Distances: EE to the nearest obstacle point; each link segment to its
   nearest point (3.44)-(3.46).
3. Task switch (§3.4): a tracking reference is paused while d_EE < ρ.
4. Setpoint; e_p (3.12); f_r (3.50), ḟ_r (the end effector's part per
   cycle, the obstacle's per camera frame: ``cloud_t``), Algorithm I;
   v_p = K_p e_p + ṗ_d + f_r (3.51); for a pose task e_o (3.17), v_o (3.18).
5. Manipulability stop (3.39): w < threshold → u = 0, latched.
6. W(θ) (3.11), σ (link repulsion), u = J_w† v + (I − J_w† J) W⁻¹ σ (3.28).
7. Safety: NaN/inf → u = 0, latched; scale the whole u to the position and
   velocity limits. A :class:`Status` set per cycle.

Steps 1-2 and 4-7 run compiled (:mod:`hri_tools.control.fused`), each through
the function of its equation; step 3 and the setpoint are Python (the task
objects), between the two kernels.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.config import Config, ControllerConfig, Segment
from hri_tools.control import fused
from hri_tools.control.errors import ControlInputError
from hri_tools.control.joint_limit_weight import JointLimitWeight
from hri_tools.control.law import Terms
from hri_tools.control.link_repulsion import LinkSegments
from hri_tools.control.record import CycleRecord, RecordLayout
from hri_tools.control.safety import first_non_finite
from hri_tools.control.status import Status
from hri_tools.control.tasks.base import CompiledReference, Reference
from hri_tools.control.tasks.obstacle_switch import TrackingSwitch
from hri_tools.control.tasks.position import gain_matrix
from hri_tools.robot.chain import Chain
from hri_tools.robot.model import RobotModel

Array = NDArray[np.float64]

_WAYPOINT_REACHED = int(Status.WAYPOINT_REACHED)
_REGULATING = int(Status.REGULATING)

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


class TaskMode(NamedTuple):
    """The task's side of a compiled run of cycles: the §3.4 switch and the clock."""

    tracking: bool  # the reference is a function of τ
    switching: bool  # the §3.4 switch is on
    regulating: bool  # the switch is regulating now
    rho: float  # ρ (m): regulate while d_EE < ρ
    hysteresis: float  # resume when d_EE ≥ ρ + this (m)
    tau: float  # the reference clock τ (s)


class CycleKernel(NamedTuple):
    """A controller's compiled cycle, for loops that run many cycles in compiled code
    (:mod:`hri_tools.replay.cycles`): what :func:`fused.sense` and :func:`fused.act`
    read (``constants``) and update in place (``state``: the controller's own
    arrays), the reference's compiled form (its q_d set) and the task's mode."""

    constants: fused.CycleConstants
    state: fused.CycleState
    reference: CompiledReference
    mode: TaskMode


def _terms_mask(terms: Terms, nearest: bool) -> int:
    return ((fused.T_JOINT_LIMITS if terms.joint_limits else 0)
            | (fused.T_LINK_REPULSION if terms.link_repulsion else 0)
            | (fused.T_EE_REPULSION if terms.ee_repulsion else 0)
            | (fused.T_DIRECTION_CHANGE if terms.direction_change else 0)
            | (fused.T_POSITION_GUARD if terms.position_guard else 0)
            | (fused.T_VELOCITY_LIMITS if terms.velocity_limits else 0)
            | (fused.T_NEAREST if nearest else 0))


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
        JointLimitWeight(chain.lower, chain.upper)  # raises on unusable limits
        self.switch = TrackingSwitch(c.rho, self.options.switch_hysteresis)
        self.v_limit = chain.velocity * self.options.velocity_limit_scale
        self.layout = RecordLayout(chain.n, len(self.links.names))
        self._setup_kernels()
        self.reset()

    def _setup_kernels(self) -> None:
        """Constant arrays and scalars of the compiled cycle."""
        c, ch = self.config, self.chain
        try:
            K_p, K_o = gain_matrix(c.k_p), gain_matrix(c.k_o)
        except ValueError as exc:
            raise ControlInputError(f"controller: {exc}") from None
        tip = ch.link(ch.tip)
        if tip.anchor < 0:
            raise ControlInputError(f"controller: the tip of chain {ch.name} moves with no joint")
        terms_mask = _terms_mask(self.terms, c.obstacles == "nearest")
        params = np.zeros(fused.N_PARAMS)
        params[fused.P_K_LO] = c.k_lo
        params[fused.P_V_MAX] = c.v_max
        params[fused.P_RHO] = c.rho
        params[fused.P_B] = c.b
        params[fused.P_FDOT_MAX] = c.fdot_r_max
        params[fused.P_C] = c.c
        params[fused.P_NEAR_MARGIN] = self.options.near_limit_margin
        params[fused.P_MIN_W] = c.min_manipulability
        params[fused.P_DAMPING] = c.damping
        limits = np.ascontiguousarray(np.vstack([ch.lower, ch.upper, self.v_limit]),
                                      dtype=float)
        sl = self.layout.slices
        self._s_p, self._s_quat = sl["p"], sl["quat"]
        self._s_d_ee, self._s_u = sl["d_ee"], sl["u"]
        links = self.links
        fixed, axes, prismatic = ch.kernel_arrays
        self.constants = fused.CycleConstants(
            fixed, axes, prismatic, int(tip.anchor),
            np.ascontiguousarray(tip.offset, dtype=float), links.anchors, links.offsets,
            links.eta_lim, links.n_active, self.layout.offsets, terms_mask, params, self.m,
            K_p, K_o, limits)
        # the cycle's state, updated in place by fused.act: the previous f_r, ḟ_r's two
        # parts and the previous cloud's stamp (for ḟ_r), the previous |∂H/∂θ| (for the
        # switch of (3.11)), and whether each is missing
        self.state = fused.CycleState(np.zeros((6, ch.n)), np.zeros(3), np.zeros(3),
                                      np.zeros((2, 3)), np.zeros(1), np.zeros(ch.n),
                                      np.ones(3, dtype=np.bool_))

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
        self.switch.reset()
        self.reference.reset()
        self.state.first[:] = True
        self._q_hold: Array | None = None
        self.stopped: Status = Status.OK
        self.stop_message = ""

    @property
    def switches(self) -> list:
        """The tracking/regulation switch events so far."""
        return self.switch.switches

    def kernel(self) -> CycleKernel | None:
        """The next cycles' compiled form (:class:`CycleKernel`), or None when the next
        cycle must run in :meth:`step`: stopped, before the first cycle (the held
        orientation), or a reference with no compiled form."""
        ref = self.reference.compiled()
        if self.stopped or self._q_hold is None or ref is None:
            return None
        tracking = bool(self.reference.tracking)
        switching = tracking and self.terms.task_switch
        q_d = _vec(ref.q_d if ref.q_d is not None else self._q_hold, 4)
        sw = self.switch
        mode = TaskMode(tracking, switching, switching and sw.regulating, sw.rho,
                        sw.hysteresis, sw.tau)
        return CycleKernel(self.constants, self.state, ref._replace(q_d=q_d), mode)

    def after_kernel(self, tau: float, last_tau: float) -> None:
        """Catch up after compiled cycles: the reference clock is now ``tau``; the
        last setpoint was taken at ``last_tau``."""
        self.switch.tau = tau
        self.reference.after_compiled(last_tau)

    # ------------------------------------------------------------------ inputs
    def _inputs(self, theta: ArrayLike, obstacles: ArrayLike | None,
                dt: float) -> tuple[Array, Array]:
        th = theta
        if not (isinstance(th, np.ndarray) and th.dtype == np.float64 and th.ndim == 1
                and th.flags.c_contiguous):
            th = np.ascontiguousarray(theta, dtype=float).reshape(-1)
        if th.shape[0] != self.chain.n:
            raise ControlInputError(f"controller: expected {self.chain.n} joint values for "
                                    f"chain {self.chain.name}, got {th.shape[0]}")
        if obstacles is None:
            P = np.zeros((0, 3))
        else:
            P = obstacles
            if not (isinstance(P, np.ndarray) and P.dtype == np.float64
                    and P.flags.c_contiguous):
                P = np.ascontiguousarray(obstacles, dtype=float)
            if P.ndim == 1 and P.size == 0:
                P = P.reshape(0, 3)
            if P.ndim != 2 or P.shape[1] != 3:
                raise ControlInputError(f"controller: obstacle points must be (N, 3), got "
                                        f"shape {P.shape}")
        if not (dt > 0 and math.isfinite(dt)):
            raise ControlInputError(f"controller: dt must be > 0, got {dt!r}")
        return th, P

    def check_cloud_t(self, t: float, cloud_t: float | None) -> float:
        """The stamp (s) of the cloud a cycle at ``t`` (s) sees, checked: ``cloud_t``,
        or ``t`` when None (a cloud of this cycle). NaN (no cloud yet) only before
        the first frame; otherwise finite, at most ``t`` and not before the
        previous frame's stamp — a stamp going backwards would make the frame
        interval of ḟ_obs negative (:func:`~hri_tools.control.direction_change.
        frame_rate`). Raises :class:`ControlInputError` naming the values."""
        stamp = float(t) if cloud_t is None else float(cloud_t)
        s = self.state
        seen = not s.first[1] and not math.isnan(s.stamp[0])
        if math.isnan(stamp):
            if seen:
                raise ControlInputError(f"controller: cloud stamp NaN at t = {t!r} s after a "
                                        f"frame stamped {s.stamp[0]!r} s")
            return stamp
        if not math.isfinite(stamp) or stamp > t:
            raise ControlInputError(f"controller: cloud stamp {stamp!r} s must be finite and "
                                    f"at most the cycle time t = {t!r} s")
        if seen and stamp < s.stamp[0]:
            raise ControlInputError(f"controller: cloud stamp {stamp!r} s at t = {t!r} s is "
                                    f"before the previous frame's, {s.stamp[0]!r} s")
        return stamp

    def _stopped_record(self, th: Array, t: float, dt: float, status: Status,
                        message: str) -> CycleRecord:
        L = self.layout
        row = L.empty()
        sl = L.slices
        for name, value in (("t", t), ("dt", dt), ("tau", self.switch.tau),
                            ("status", int(status)), ("regulating", 0.0),
                            ("waypoint", int(getattr(self.reference, "index", -1))),
                            ("theta", th), ("sigma", 0.0), ("w_diag", 1.0), ("u_task", 0.0),
                            ("u_null", 0.0), ("u", 0.0), ("scale", 0.0)):
            row[sl[name]] = value
        return CycleRecord(row, L, message)

    def _stop(self, flag: Status, message: str) -> None:
        if not self.stopped:
            self.stopped = flag
            self.stop_message = message

    # ------------------------------------------------------------------ cycle
    def step(self, theta: ArrayLike, obstacles: ArrayLike | None, t: float,
             dt: float, cloud_t: float | None = None) -> tuple[Array, CycleRecord]:
        """One control cycle: joint velocities u (n) and the cycle's record.

        ``theta``: the chain's joint angles (n, rad); ``obstacles``: points (N, 3, base
        frame, m); ``t``, ``dt``: the cycle's time and period (s); ``cloud_t``: the
        stamp of the camera frame the points come from (s), held with the cloud
        between frames; None (default): a cloud of this cycle (``cloud_t = t``).
        ḟ_r takes the obstacle's motion between frames from it
        (:func:`~hri_tools.control.direction_change.frame_rate`)."""
        th, P = self._inputs(theta, obstacles, dt)
        stamp = self.check_cloud_t(t, cloud_t)
        n = self.chain.n
        if self.stopped:
            return np.zeros(n), self._stopped_record(th, t, dt, self.stopped,
                                                     self.stop_message)
        row = np.empty(self.layout.size)
        # 1-2. kinematics, distances, both fields
        outcome, status, n_bad = fused.sense(th, P, row, self.constants, self.state)
        if outcome != fused.SENSE_OK:
            what = ("the joint angles θ" if outcome == fused.SENSE_BAD_THETA
                    else f"{n_bad} obstacle point(s)")
            self._stop(Status.INVALID_VALUE,
                       f"non-finite value in {what} at t = {t:.6g} s: stopped")
            return np.zeros(n), self._stopped_record(th, t, dt, self.stopped,
                                                     self.stop_message)
        # 3. task switch (§3.4) and the setpoint
        p = row[self._s_p]
        quat = row[self._s_quat]
        if self._q_hold is None:
            self._q_hold = quat.copy()
        reference = self.reference
        regulating = False
        if reference.tracking and self.terms.task_switch:
            regulating = self.switch.update(row[self._s_d_ee], t)
        sp = reference.setpoint(self.switch.tau, p, quat, t)
        if getattr(reference, "switched", False):
            status |= _WAYPOINT_REACHED
        pd_dot, w_d = sp.pd_dot, sp.w_d
        if regulating:
            status |= _REGULATING
            pd_dot, w_d = _ZERO3, None
        q_d = sp.q_d if sp.q_d is not None else self._q_hold
        # 4-7. task velocities, Algorithm I, w, W, the law, the scalings
        outcome, status, w = fused.act(
            row, self.constants, self.state, _vec(sp.p_d, 3), _vec(pd_dot, 3), _vec(q_d, 4),
            _ZERO3 if w_d is None else _vec(w_d, 3), float(t), float(dt),
            stamp, self.switch.tau,
            regulating, int(getattr(reference, "index", -1)), status)
        message = ""
        if outcome == fused.ACT_SINGULAR:
            message = (f"manipulability w = {w:.3g} below {self.config.min_manipulability:.3g} "
                       f"at t = {t:.6g} s: stopped")
            self._stop(Status.SINGULAR_STOP, message)
        elif outcome == fused.ACT_INVALID:
            sl = self.layout.slices
            w_inv = 1.0 / row[sl["w_diag"]]
            v = np.concatenate((row[sl["v_p"]], row[sl["v_o"]]))[: self.m]
            bad = first_non_finite({"task velocity v": v, "link repulsion σ": row[sl["sigma"]],
                                    "joint-limit weight W⁻¹": w_inv,
                                    "task term J_w† v": row[sl["u_task"]],
                                    "null-space term": row[sl["u_null"]]}) or "control u"
            message = f"non-finite value in the {bad} at t = {t:.6g} s: stopped"
            self._stop(Status.INVALID_VALUE, message)
        elif reference.tracking:
            self.switch.tick(dt)
        u = row[self._s_u].copy()
        return u, CycleRecord(row, self.layout, message)


def _vec(x: ArrayLike, size: int) -> Array:
    """``x`` as a C-contiguous float64 vector (no copy when it already is one)."""
    if (isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape == (size,)
            and x.flags.c_contiguous):
        return x
    return np.ascontiguousarray(x, dtype=float).reshape(size)
