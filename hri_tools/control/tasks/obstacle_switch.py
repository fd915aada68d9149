"""Tracking → regulation while an obstacle is within ρ of the EE (§3.4).

While the nearest obstacle point is within ρ of the end effector, trajectory
tracking is suspended: the reference clock τ pauses and the current reference
point is regulated (ṗ_d = 0). When the obstacle leaves, tracking resumes from
the same point. Every switch is recorded (the circles of Figs. 3.21, 3.26).
"""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from hri_tools.control.errors import ControlInputError


@njit(cache=True)
def switch_mode(regulating: bool, distance: float, rho: float, hysteresis: float) -> bool:
    """The mode after a cycle at EE-obstacle ``distance``: regulation starts when
    d < ρ and ends when d ≥ ρ + ``hysteresis`` (§3.4); True = regulating."""
    if not regulating:
        return distance < rho
    return not distance >= rho + hysteresis


@dataclass(frozen=True)
class SwitchEvent:
    """A switch at cycle time ``t`` and reference time ``tau``: to regulation
    (``regulating`` True) or back to tracking, with the EE-obstacle distance."""

    t: float
    tau: float
    regulating: bool
    distance: float


class TrackingSwitch:
    """The pausing reference clock τ and the tracking/regulation mode.

    Regulation starts when the distance d < ρ and ends when d ≥ ρ + ``hysteresis``.
    """

    def __init__(self, rho: float, hysteresis: float = 0.0) -> None:
        if not rho > 0 or hysteresis < 0:
            raise ControlInputError(f"tracking switch: need ρ > 0 and hysteresis ≥ 0, got "
                                    f"{rho!r}, {hysteresis!r}")
        self.rho = float(rho)
        self.hysteresis = float(hysteresis)
        self.reset()

    def reset(self) -> None:
        """τ = 0, tracking, no events."""
        self.tau = 0.0
        self.regulating = False
        self.switches: list[SwitchEvent] = []

    def update(self, distance: float, t: float) -> bool:
        """Decide this cycle's mode from the EE-obstacle distance; True = regulating."""
        mode = bool(switch_mode(self.regulating, float(distance), self.rho, self.hysteresis))
        if mode != self.regulating:
            self.regulating = mode
            self.switches.append(SwitchEvent(t, self.tau, mode, float(distance)))
        return self.regulating

    def tick(self, dt: float) -> None:
        """Advance τ by ``dt`` unless regulating."""
        if not self.regulating:
            self.tau += dt
