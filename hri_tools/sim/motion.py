"""Scripted robot motion for recordings: joint keyframes, or a Cartesian reference
followed by resolved-rate differential IK.

This is *not* the dissertation's controller (no obstacle avoidance, no
joint-limit weighting): it only makes the arm move along the scenario's task
path so that recordings have a moving robot. Closed-loop recording with the
controller comes from the control and replay packages.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hri_tools.geometry import quaternion as quat
from hri_tools.robot import Chain, RobotModel

Array = NDArray[np.float64]


def min_jerk(tau: float) -> tuple[float, float]:
    """Minimum-jerk profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and ds/dτ, τ clipped to [0, 1]."""
    t = min(max(tau, 0.0), 1.0)
    return 10 * t**3 - 15 * t**4 + 6 * t**5, 30 * t**2 - 60 * t**3 + 30 * t**4


class Motion:
    """A joint velocity command as a function of time and the current configuration."""

    def command(self, t: float, q: Array) -> Array:
        """Joint velocities (15) at time ``t`` for configuration ``q`` (15)."""
        raise NotImplementedError


class HoldMotion(Motion):
    """Stand still."""

    def __init__(self, n: int) -> None:
        self.n = n

    def command(self, t: float, q: Array) -> Array:
        """Zero."""
        return np.zeros(self.n)


@dataclass
class JointKeyframes(Motion):
    """Minimum-jerk moves between full configurations ``qs`` (N, 15) reached at
    ``times``; ``u = q̇_ref + k (q_ref − q)`` so that the inner loop's lag is
    corrected."""

    times: Array
    qs: Array
    gain: float = 20.0

    def reference(self, t: float) -> tuple[Array, Array]:
        """q_ref(t) and q̇_ref(t)."""
        T, Q = self.times, self.qs
        if t <= T[0]:
            return Q[0].copy(), np.zeros(Q.shape[1])
        if t >= T[-1]:
            return Q[-1].copy(), np.zeros(Q.shape[1])
        i = int(np.searchsorted(T, t, side="right")) - 1
        span = T[i + 1] - T[i]
        s, ds = min_jerk((t - T[i]) / span)
        dq = Q[i + 1] - Q[i]
        return Q[i] + s * dq, ds / span * dq

    def command(self, t: float, q: Array) -> Array:
        """Feed-forward plus position feedback."""
        q_ref, qd_ref = self.reference(t)
        return qd_ref + self.gain * (q_ref - q)


class CartesianReference:
    """A desired end-effector position p_d(t) with its velocity ṗ_d(t)."""

    def at(self, t: float) -> tuple[Array, Array]:
        """(p_d, ṗ_d) at ``t``."""
        raise NotImplementedError


@dataclass
class WaypointReference(CartesianReference):
    """From ``start`` through ``waypoints`` in straight lines at ``speed`` (m/s,
    minimum-jerk per segment, peak 1.875 × speed), pausing ``hold`` s at each."""

    start: Array
    waypoints: Array
    speed: float = 0.1
    hold: float = 1.0

    def __post_init__(self) -> None:
        pts = np.vstack([self.start, self.waypoints])
        self._pts = pts
        self._durations = np.linalg.norm(np.diff(pts, axis=0), axis=1) / self.speed

    def at(self, t: float) -> tuple[Array, Array]:
        """Position and velocity along the segments."""
        for i, dur in enumerate(self._durations):
            if t < dur:
                s, ds = min_jerk(t / dur)
                d = self._pts[i + 1] - self._pts[i]
                return self._pts[i] + s * d, ds / dur * d
            t -= dur
            if t < self.hold:
                return self._pts[i + 1].copy(), np.zeros(3)
            t -= self.hold
        return self._pts[-1].copy(), np.zeros(3)

    @property
    def duration(self) -> float:
        """Time to pass every waypoint, pauses included."""
        return float(self._durations.sum() + self.hold * len(self._durations))


@dataclass
class CircleReference(CartesianReference):
    """``p_d(t) = c + r (cos ωt e₁ + sin ωt e₂)`` starting at ``start`` (on the
    circle), in the plane with normal ``normal``, one turn per ``period``."""

    center: Array
    start: Array
    normal: Array
    period: float

    def __post_init__(self) -> None:
        e1 = self.start - self.center
        self.radius = float(np.linalg.norm(e1))
        n = self.normal / np.linalg.norm(self.normal)
        e1 = e1 - np.dot(e1, n) * n
        self._e1 = e1 / np.linalg.norm(e1)
        self._e2 = np.cross(n, self._e1)

    def at(self, t: float) -> tuple[Array, Array]:
        """Position and velocity on the circle."""
        w = 2 * np.pi / self.period
        c, s = np.cos(w * t), np.sin(w * t)
        p = self.center + self.radius * (c * self._e1 + s * self._e2)
        v = self.radius * w * (-s * self._e1 + c * self._e2)
        return p, v


@dataclass
class HoldReference(CartesianReference):
    """A fixed point (regulation)."""

    point: Array

    def at(self, t: float) -> tuple[Array, Array]:
        """The point, at rest."""
        return self.point.copy(), np.zeros(3)


class CartesianMotion(Motion):
    """Resolved-rate tracking of a reference with chain ``chain``'s tip:
    ``u = J⁺ (ẋ_d + K e) + (I − J⁺J) k_n (q_rest − q)`` (damped pseudo-inverse),
    position only or with the start orientation held (``hold_orientation``)."""

    def __init__(self, model: RobotModel, chain: str, reference: CartesianReference,
                 q_rest: Array, hold_orientation: bool = True, gain: float = 20.0,
                 null_gain: float = 1.0, damping: float = 1e-3) -> None:
        self.model = model
        self.chain: Chain = model.chain(chain)
        self.idx = model.chain_indices(chain)
        self.reference = reference
        self.q_rest = np.asarray(q_rest, dtype=float)[self.idx]
        self.gain, self.null_gain, self.damping = gain, null_gain, damping
        T0 = self.chain.link_pose(self.q_rest)
        self.q_d = quat.from_matrix(T0[:3, :3]) if hold_orientation else None

    def command(self, t: float, q: Array) -> Array:
        """Joint velocities for the chain; zero for the other joints."""
        qc = q[self.idx]
        T, J = self.chain.fk_jacobian(qc)
        p_d, v_d = self.reference.at(t)
        e = self.gain * (p_d - T[:3, 3]) + v_d
        if self.q_d is not None:
            e_o = quat.orientation_error(self.q_d, quat.from_matrix(T[:3, :3]))
            e = np.concatenate([e, self.gain * e_o])
        else:
            J = J[:3]
        m = J.shape[0]
        J_pinv = J.T @ np.linalg.solve(J @ J.T + self.damping**2 * np.eye(m), np.eye(m))
        null = np.eye(self.chain.n) - J_pinv @ J
        u = J_pinv @ e + null @ (self.null_gain * (self.q_rest - qc))
        out = np.zeros(self.model.n)
        out[self.idx] = u
        return out
