"""Point-to-point motion through waypoints (simulations I and II).

Each waypoint is regulated (ṗ_d = 0) until the EE is within ``tol`` of it;
then, after holding it for ``hold`` s (0: at once), the next one becomes the
setpoint. The cycle times at which each is reached are recorded in
:attr:`Waypoints.reached`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hri_tools.control.errors import ControlInputError
from hri_tools.control.tasks.base import (
    REF_WAYPOINTS,
    Array,
    CompiledReference,
    Reference,
    Setpoint,
)
from hri_tools.control.tasks.regulation import _quat


@dataclass(frozen=True)
class WaypointEvent:
    """Waypoint ``index`` reached at cycle time ``t`` with position error ``error`` (m)."""

    index: int
    t: float
    error: float


class Waypoints(Reference):
    """Regulate each of ``points`` (W, 3, base frame, m) in turn, switching within
    ``tol`` (m) after holding the reached one ``hold`` s (the last is held for good)."""

    tracking = False

    def __init__(self, points: ArrayLike, tol: float = 0.005,
                 q_d: ArrayLike | None = None, *, hold: float = 0.0) -> None:
        P = np.asarray(points, dtype=float)
        if P.ndim != 2 or P.shape[1] != 3 or len(P) == 0 or not np.all(np.isfinite(P)):
            raise ControlInputError(f"waypoints: expected a non-empty (W, 3) array of finite "
                                    f"numbers, got shape {P.shape}")
        if not tol > 0:
            raise ControlInputError(f"waypoints: tolerance must be > 0, got {tol!r}")
        if not (hold >= 0 and np.isfinite(hold)):
            raise ControlInputError(f"waypoints: hold must be ≥ 0 s, got {hold!r}")
        self.points = P
        self.tol = float(tol)
        self.hold = float(hold)
        self.q_d = _quat(q_d, "waypoints q_d")
        self.reset()

    def reset(self) -> None:
        """Back to the first waypoint, no events."""
        self.index = 0
        self.reached: list[WaypointEvent] = []
        self.switched = False
        self._done = False
        self.hold_until = -np.inf  # s: holding the reached waypoint until then

    @property
    def done(self) -> bool:
        """True once the last waypoint has been reached."""
        return self._done

    def setpoint(self, tau: float, p: Array, quat: Array, t: float) -> Setpoint:
        """The current waypoint, after switching if ``p`` is within ``tol`` of it."""
        self.switched = False
        if self.hold_until > -np.inf:
            if t >= self.hold_until:  # the hold is over: on to the next
                self.hold_until = -np.inf
                self.index += 1
        elif not self._done:
            err = float(np.linalg.norm(self.points[self.index] - p))
            if err < self.tol:
                self.reached.append(WaypointEvent(self.index, t, err))
                self.switched = True
                if self.index + 1 == len(self.points):
                    self._done = True
                elif self.hold > 0:
                    self.hold_until = t + self.hold
                else:
                    self.index += 1
        return Setpoint(self.points[self.index], np.zeros(3), self.q_d, None)

    def compiled(self) -> CompiledReference:
        """The waypoints for the compiled cycles (``values`` = (tol, end of the hold
        (s), −inf when not holding)): they regulate the current point and leave every
        switch to :meth:`setpoint`."""
        return CompiledReference(REF_WAYPOINTS, np.array([self.tol, self.hold_until]),
                                 self.points, self.index, self._done, self.q_d)

    def after_compiled(self, tau: float) -> None:
        """No switch happened in the compiled cycles."""
        self.switched = False
