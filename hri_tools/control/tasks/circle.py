"""Tracking a circle in a plane (simulations III-VI)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from hri_tools.control.errors import ControlInputError
from hri_tools.control.tasks.base import REF_CIRCLE, Array, CompiledReference, Reference, Setpoint
from hri_tools.control.tasks.regulation import _quat, _vec3


class Circle(Reference):
    """p_d(τ) = c + R (cos φ e₁ + sin φ e₂), φ = φ₀ + 2π τ/T, and its derivative ṗ_d.

    e₁ is ``axis`` projected on the plane of unit normal ``normal`` (default:
    the base axis least aligned with the normal), e₂ = n × e₁. After ``laps``
    turns (None: never) the last point is held with ṗ_d = 0.
    """

    tracking = True

    def __init__(self, center: ArrayLike, radius: float, normal: ArrayLike, period: float,
                 phase: float = 0.0, axis: ArrayLike | None = None,
                 laps: float | None = None, q_d: ArrayLike | None = None) -> None:
        self.center = _vec3(center, "circle center")
        n = _vec3(normal, "circle normal")
        if not radius > 0 or not period > 0:
            raise ControlInputError(f"circle: radius and period must be > 0, got {radius!r}, "
                                    f"{period!r}")
        if laps is not None and not laps > 0:
            raise ControlInputError(f"circle: laps must be > 0, got {laps!r}")
        nn = float(np.linalg.norm(n))
        if nn == 0.0:
            raise ControlInputError("circle: the normal must not be zero")
        n = n / nn
        if axis is None:
            a = np.zeros(3)
            a[int(np.argmin(np.abs(n)))] = 1.0
        else:
            a = _vec3(axis, "circle axis")
        e1 = a - (a @ n) * n
        if float(np.linalg.norm(e1)) < 1e-9:
            raise ControlInputError("circle: axis is parallel to the normal")
        self.e1 = e1 / np.linalg.norm(e1)
        self.e2 = np.cross(n, self.e1)
        self.normal = n
        self.radius = float(radius)
        self.period = float(period)
        self.phase = float(phase)
        self.laps = None if laps is None else float(laps)
        self.q_d = _quat(q_d, "circle q_d")
        self._tau = 0.0
        # (c, e₁, e₂, R, T, φ₀, end of the last lap or inf): circle_point's input
        end = math.inf if self.laps is None else self.laps * self.period
        self._values = np.array([*self.center, *self.e1, *self.e2, self.radius,
                                 self.period, self.phase, end])

    def point(self, tau: float) -> tuple[Array, Array]:
        """p_d(τ) and ṗ_d(τ) (ṗ_d = 0 after the last lap)."""
        p, v = np.empty(3), np.empty(3)
        circle_point(self._values, float(tau), p, v)
        return p, v

    def compiled(self) -> CompiledReference:
        """The circle for the compiled cycles."""
        return CompiledReference(REF_CIRCLE, self._values, np.zeros((1, 3)), -1, False, self.q_d)

    def after_compiled(self, tau: float) -> None:
        """The last setpoint's reference time (for :attr:`done`)."""
        self._tau = tau

    @property
    def done(self) -> bool:
        """True once ``laps`` turns of the reference clock have run."""
        return self.laps is not None and self._tau >= self.laps * self.period

    def setpoint(self, tau: float, p: Array, quat: Array, t: float) -> Setpoint:
        """The circle's point and velocity at reference time ``tau``."""
        self._tau = tau
        p_d, v_d = self.point(tau)
        return Setpoint(p_d, v_d, self.q_d, None)


@njit(cache=True)
def circle_point(values: Array, tau: float, p: Array, v: Array) -> None:
    """p_d(τ) = c + R (cos φ e₁ + sin φ e₂), φ = φ₀ + 2π τ/T, into ``p`` and its
    derivative ṗ_d into ``v`` (0, the point held, once τ ≥ the end of the last lap);
    ``values`` = (c, e₁, e₂, R, T, φ₀, end)."""
    end = values[12]
    moving = tau < end
    tt = tau if moving else end
    w = 2.0 * math.pi / values[10]
    phi = values[11] + w * tt
    c = math.cos(phi)
    s = math.sin(phi)
    r = values[9]
    for i in range(3):
        p[i] = values[i] + r * (c * values[3 + i] + s * values[6 + i])
    if not moving:
        for i in range(3):
            v[i] = 0.0
        return
    rw = r * w
    for i in range(3):
        v[i] = rw * (-s * values[3 + i] + c * values[6 + i])
