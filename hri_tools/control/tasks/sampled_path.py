"""Tracking a sampled path p_d(τ_k) with its velocity ṗ_d."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from hri_tools.control.errors import ControlInputError
from hri_tools.control.tasks.base import Array, Reference, Setpoint
from hri_tools.control.tasks.regulation import _quat


class SampledPath(Reference):
    """A path through ``points`` (T, 3) at increasing ``times`` (T,), from τ = times[0].

    With ``velocities`` (T, 3) the path is the cubic Hermite interpolant of the
    samples and their velocities, and ṗ_d its exact derivative; without, it is
    piecewise linear and ṗ_d the slope of the current piece. Before the first
    sample and after the last, the end point is held with ṗ_d = 0.
    """

    tracking = True

    def __init__(self, times: ArrayLike, points: ArrayLike, velocities: ArrayLike | None = None,
                 q_d: ArrayLike | None = None) -> None:
        t = np.asarray(times, dtype=float)
        P = np.asarray(points, dtype=float)
        if t.ndim != 1 or len(t) < 2 or P.shape != (len(t), 3):
            raise ControlInputError(f"sampled path: need ≥ 2 times and a (T, 3) array of "
                                    f"points, got {t.shape} and {P.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(P))):
            raise ControlInputError("sampled path: times and points must be finite")
        if not np.all(np.diff(t) > 0):
            raise ControlInputError("sampled path: times must be strictly increasing")
        V = None
        if velocities is not None:
            V = np.asarray(velocities, dtype=float)
            if V.shape != P.shape or not np.all(np.isfinite(V)):
                raise ControlInputError(f"sampled path: velocities must be finite and shaped "
                                        f"like the points {P.shape}, got {V.shape}")
        self.times, self.points, self.velocities = t, P, V
        self.q_d = _quat(q_d, "sampled path q_d")
        self._tau = float(t[0])

    def point(self, tau: float) -> tuple[Array, Array]:
        """p_d(τ) and ṗ_d(τ)."""
        t, P, V = self.times, self.points, self.velocities
        if tau <= t[0]:
            return P[0].copy(), np.zeros(3)
        if tau >= t[-1]:
            return P[-1].copy(), np.zeros(3)
        k = int(np.searchsorted(t, tau, side="right")) - 1
        h = t[k + 1] - t[k]
        s = (tau - t[k]) / h
        if V is None:
            slope = (P[k + 1] - P[k]) / h
            return P[k] + s * (P[k + 1] - P[k]), slope
        s2, s3 = s * s, s * s * s
        h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
        d00, d10, d01, d11 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, -6 * s2 + 6 * s, 3 * s2 - 2 * s
        p = h00 * P[k] + h10 * h * V[k] + h01 * P[k + 1] + h11 * h * V[k + 1]
        v = (d00 * P[k] + d01 * P[k + 1]) / h + d10 * V[k] + d11 * V[k + 1]
        return p, v

    @property
    def done(self) -> bool:
        """True once the reference clock has passed the last sample."""
        return self._tau >= self.times[-1]

    def setpoint(self, tau: float, p: Array, quat: Array, t: float) -> Setpoint:
        """The path's point and velocity at reference time ``times[0] + tau``."""
        self._tau = float(self.times[0]) + tau
        p_d, v_d = self.point(self._tau)
        return Setpoint(p_d, v_d, self.q_d, None)
