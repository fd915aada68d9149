"""The control cycles between two camera frames, run in compiled code.

Between frames the obstacle cloud is held, so a run of cycles depends only on
the controller's state and the plant's: :func:`run_cycles` runs them in one
compiled loop. Each cycle is :meth:`Controller.step <hri_tools.control.Controller.step>`'s
sequence through the same kernels (:func:`fused.sense
<hri_tools.control.fused.sense>`, the §3.4 switch's
:func:`~hri_tools.control.tasks.obstacle_switch.switch_mode`, the reference's
:func:`~hri_tools.control.tasks.setpoint_kernel.setpoint_kernel`,
:func:`fused.act <hri_tools.control.fused.act>`) followed by the plant's
closed-form step (:func:`~hri_tools.sim.plant_kernels._step_chain`), so the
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
from hri_tools.control.record import F_D_EE, F_P, F_U
from hri_tools.control.status import Status
from hri_tools.control.tasks.base import REF_WAYPOINTS
from hri_tools.control.tasks.obstacle_switch import switch_mode
from hri_tools.control.tasks.setpoint_kernel import setpoint_kernel
from hri_tools.replay.loop import ClosedLoop
from hri_tools.sim.errors import CommandError
from hri_tools.sim.plant import Plant
from hri_tools.sim.plant_kernels import _step_chain

Array = NDArray[np.float64]

_SENSE_OK = fused.SENSE_OK
_ACT_OK = fused.ACT_OK
_REGULATING = int(Status.REGULATING)


@njit(cache=True)
def run_cycles(n, P, q, qd, steps0, idx,
               off, J6, f_r_raw, fixed, axes, prismatic, tip_anchor, tip_offset,
               seg_anchors, seg_offsets, eta_lim, seg_active, terms, params,
               m, f_r_prev, w_prev, first, K_p, K_o, limits,
               kind, values, points, index, done, q_d, tracking, switching, regulating, rho,
               hysteresis, tau, lower, upper, vmax, dt, alpha, kinematic, rows, qs):
    """Up to ``n`` cycles (module doc) from the plant state (q, qd) at step
    ``steps0``, in place on (q, qd) and the controller's state arrays; cycle k's
    record into ``rows[k]`` and its configuration (before the command) into
    ``qs[k]``. Returns (cycles run, τ after them, τ of the last setpoint, whether
    a command was not finite)."""
    nc = idx.shape[0]
    nq = q.shape[0]
    th = np.empty(nc)
    p_d = np.empty(3)
    pd_dot = np.empty(3)
    w_d = np.zeros(3)
    keep_f = np.empty(3)
    keep_w = np.empty(w_prev.shape[0])
    keep_first = np.empty(2, dtype=np.bool_)
    u_cmd = np.empty(nq)
    cut = np.empty(nq, dtype=np.bool_)
    hit = np.empty(nq, dtype=np.bool_)
    waypoint = index if kind == REF_WAYPOINTS else -1
    last_tau = tau
    for k in range(n):
        for i in range(nc):
            th[i] = q[idx[i]]
        row = rows[k]
        outcome, status, _ = fused.sense(th, P, row, off, J6, f_r_raw, fixed, axes, prismatic,
                                         tip_anchor, tip_offset, seg_anchors, seg_offsets,
                                         eta_lim, seg_active, terms, params)
        if outcome != _SENSE_OK:
            return k, tau, last_tau, False
        if switching and switch_mode(regulating, row[off[F_D_EE]], rho,
                                     hysteresis) != regulating:
            return k, tau, last_tau, False
        if not setpoint_kernel(kind, values, points, index, done, tau,
                               row[off[F_P]:off[F_P] + 3], p_d, pd_dot):
            return k, tau, last_tau, False
        if regulating:
            status |= _REGULATING
            pd_dot[:] = 0.0
        keep_f[:] = f_r_prev
        keep_w[:] = w_prev
        keep_first[:] = first
        t = (steps0 + k) * dt
        outcome, status, _ = fused.act(row, off, J6, m, p_d, pd_dot, q_d, w_d, f_r_raw,
                                       f_r_prev, w_prev, first, terms, params, K_p, K_o,
                                       limits, t, dt, tau, regulating, waypoint, status)
        if outcome != _ACT_OK:
            f_r_prev[:] = keep_f
            w_prev[:] = keep_w
            first[:] = keep_first
            return k, tau, last_tau, False
        last_tau = tau
        if tracking and not regulating:
            tau += dt
        for i in range(nq):
            qs[k, i] = q[i]
        _, finite, _ = _step_chain(row[off[F_U]:off[F_U] + nc], idx, q, qd, lower, upper, vmax,
                                   dt, alpha, kinematic, u_cmd, cut, hit)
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
        """Up to ``n`` cycles; returns the configurations (K, 15) before each command
        of the K ≤ n cycles run (K = 0 when the next cycle must run in Python)."""
        ctl = self.loop.controller
        kernel = ctl.kernel() if n > 0 else None
        if kernel is None or self.step is None:
            return np.zeros((0, self.plant.model.n))
        P = np.ascontiguousarray(self.loop.obstacles, dtype=float).reshape(-1, 3)
        q, qd = self.plant.state()
        rows = np.empty((n, ctl.layout.size))
        qs = np.empty((n, q.shape[0]))
        ref, s = kernel.reference, self.step
        done, tau, last_tau, bad = run_cycles(
            n, P, q, qd, self.plant.steps, self.idx, *kernel.sense, *kernel.act, ref.kind,
            ref.values, ref.points, ref.index, ref.done,
            kernel.q_d, kernel.tracking, kernel.switching, kernel.regulating, kernel.rho,
            kernel.hysteresis, kernel.tau, s.lower, s.upper, s.vmax, s.dt, s.alpha,
            s.kinematic, rows, qs)
        if done:
            self.loop.records.extend(rows[:done])
            ctl.after_kernel(tau, last_tau)
            self.plant.set_state(q, qd, done)
        if bad:
            raise CommandError("command: joint velocities must be finite")
        return qs[:done]
