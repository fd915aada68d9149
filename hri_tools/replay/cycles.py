"""The control cycles between two camera frames, run in compiled code.

Between frames the obstacle cloud is held, so a run of cycles depends only on
the controller's state and the plant's: :func:`run_cycles` runs them in one
compiled loop. Each cycle is :meth:`Controller.step <hri_tools.control.Controller.step>`'s
sequence through the same kernels (:func:`fused.sense
<hri_tools.control.fused.sense>`, the §3.4 switch's
:func:`~hri_tools.control.tasks.obstacle_switch.switch_mode`, the reference's
:func:`~hri_tools.control.tasks.setpoint_kernel.setpoint_kernel`,
:func:`fused.act <hri_tools.control.fused.act>`) followed by the plant's
closed-form step (:func:`~hri_tools.sim.plant.step_chain`), so the
cycles are the Python loop's to the bit (tested).

Any cycle with an event stops the compiled loop before it changes any state, and
runs in Python, which records it: a switch of the §3.4 mode, a waypoint that may
be reached, a non-finite input, a manipulability stop. :class:`CompiledCycles`
returns how many cycles ran; the caller runs the next one in Python.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hri_tools.control import fused
from hri_tools.control.controller import TaskMode
from hri_tools.control.record import F_D_EE, F_P, F_U
from hri_tools.control.status import Status
from hri_tools.control.tasks.base import REF_WAYPOINTS, CompiledReference
from hri_tools.control.tasks.obstacle_switch import switch_mode
from hri_tools.control.tasks.setpoint_kernel import setpoint_kernel
from hri_tools.replay.loop import ClosedLoop
from hri_tools.sim.errors import CommandError
from hri_tools.sim.plant import Plant
from hri_tools.sim.plant_step import ClosedFormStep, step_chain

Array = NDArray[np.float64]

_SENSE_OK = fused.SENSE_OK
_ACT_OK = fused.ACT_OK
_REGULATING = int(Status.REGULATING)


@njit(cache=True)
def run_cycles(n: int, P: Array, cloud_t: float, q: Array, qd: Array, steps0: int,
               idx: NDArray[np.int64], c: fused.CycleConstants, s: fused.CycleState,
               ref: CompiledReference, mode: TaskMode, plant: ClosedFormStep, rows: Array,
               qs: Array) -> tuple[int, float, float, bool]:
    """Up to ``n`` cycles (module doc) on the held obstacle points ``P`` (N, 3,
    base frame, m) of the frame stamped ``cloud_t`` (s), from the plant state (q,
    qd: all joints, rad and rad/s) at plant step ``steps0``; ``idx``: the chain's
    joints in q. In place on (q, qd) and the controller's state ``s``; cycle k's
    record into ``rows[k]`` and its configuration (before the command) into
    ``qs[k]``. ``c``, ``s``, ``ref``, ``mode``: the controller's
    :class:`~hri_tools.control.controller.CycleKernel`; ``plant``: the plant's
    closed-form step. Returns (cycles run, τ after them (s), τ of the last setpoint
    (s), whether a command was not finite)."""
    nc = idx.shape[0]
    nq = q.shape[0]
    dt = plant.dt
    off = c.off
    th = np.empty(nc)
    p_d = np.empty(3)
    pd_dot = np.empty(3)
    w_d = np.zeros(3)
    keep_f = np.empty(3)
    keep_rates = np.empty((2, 3))
    keep_w = np.empty(s.w_prev.shape[0])
    keep_first = np.empty(3, dtype=np.bool_)
    u_cmd = np.empty(nq)
    cut = np.empty(nq, dtype=np.bool_)
    hit = np.empty(nq, dtype=np.bool_)
    waypoint = ref.index if ref.kind == REF_WAYPOINTS else -1
    regulating = mode.regulating
    tau = mode.tau
    last_tau = tau
    for k in range(n):
        for i in range(nc):
            th[i] = q[idx[i]]
        row = rows[k]
        outcome, status, _ = fused.sense(th, P, row, c, s)
        if outcome != _SENSE_OK:
            return k, tau, last_tau, False
        if mode.switching and switch_mode(regulating, row[off[F_D_EE]], mode.rho,
                                          mode.hysteresis) != regulating:
            return k, tau, last_tau, False
        t = (steps0 + k) * dt
        if not setpoint_kernel(ref.kind, ref.values, ref.points, ref.index, ref.done, tau, t,
                               row[off[F_P]:off[F_P] + 3], p_d, pd_dot):
            return k, tau, last_tau, False
        if regulating:
            status |= _REGULATING
            pd_dot[:] = 0.0
        # what act changes, kept to undo a cycle left to Python
        keep_f[:] = s.f_prev
        keep_rates[:] = s.rates
        keep_stamp = s.stamp[0]
        keep_w[:] = s.w_prev
        keep_first[:] = s.first
        outcome, status, _ = fused.act(row, c, s, p_d, pd_dot, ref.q_d, w_d, t, dt, cloud_t,
                                       tau, regulating, waypoint, status)
        if outcome != _ACT_OK:
            s.f_prev[:] = keep_f
            s.rates[:] = keep_rates
            s.stamp[0] = keep_stamp
            s.w_prev[:] = keep_w
            s.first[:] = keep_first
            return k, tau, last_tau, False
        last_tau = tau
        if mode.tracking and not regulating:
            tau += dt
        for i in range(nq):
            qs[k, i] = q[i]
        _, finite, _ = step_chain(row[off[F_U]:off[F_U] + nc], idx, q, qd, plant.lower,
                                  plant.upper, plant.vmax, dt, plant.alpha, plant.kinematic,
                                  u_cmd, cut, hit)
        if not finite:
            return k + 1, tau, last_tau, True
    return n, tau, last_tau, False


class CompiledCycles:
    """:func:`run_cycles` for a :class:`ClosedLoop` on a plant with a closed-form step."""

    def __init__(self, loop: ClosedLoop, plant: Plant) -> None:
        self.loop = loop
        self.plant = plant
        self.step = plant.closed_form()
        self.idx = np.ascontiguousarray(loop.idx, dtype=np.int64)

    def run(self, n: int) -> Array:
        """Up to ``n`` cycles; returns the configurations (K, n) before each command
        of the K ≤ n cycles run (K = 0 when the next cycle must run in Python)."""
        ctl = self.loop.controller
        kernel = ctl.kernel() if n > 0 else None
        if kernel is None or self.step is None:
            return np.zeros((0, self.plant.model.n))
        P = np.ascontiguousarray(self.loop.obstacles, dtype=float).reshape(-1, 3)
        q, qd = self.plant.state()
        rows = np.empty((n, ctl.layout.size))
        qs = np.empty((n, q.shape[0]))
        done, tau, last_tau, bad = run_cycles(
            n, P, ctl.check_cloud_t(self.plant.t, self.loop.cloud_t), q, qd, self.plant.steps,
            self.idx, kernel.constants, kernel.state,
            kernel.reference, kernel.mode, self.step, rows, qs)
        if done:
            self.loop.records.extend(rows[:done])
            ctl.after_kernel(tau, last_tau)
            self.plant.set_state(q, qd, done)
        if bad:
            raise CommandError("command: joint velocities must be finite")
        return qs[:done]
