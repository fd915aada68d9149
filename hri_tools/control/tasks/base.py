"""The tiny base of every reference: what a task must give the controller each cycle."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class Setpoint(NamedTuple):
    """Desired EE position p_d, velocity ṗ_d, orientation q_d (unit quaternion,
    scalar first; None = hold the orientation of the first cycle) and angular
    velocity ω_d, all in the base frame (a named tuple: made every cycle)."""

    p_d: Array
    pd_dot: Array
    q_d: Array | None = None
    w_d: Array | None = None


# kinds of :class:`CompiledReference`
REF_REGULATION, REF_WAYPOINTS, REF_CIRCLE = 0, 1, 2


class CompiledReference(NamedTuple):
    """A reference in the form the compiled cycles read
    (:mod:`hri_tools.control.tasks.setpoint_kernel`): its kind, its numbers, its
    points (W, 3) and the current point's index."""

    kind: int
    values: Array
    points: Array
    index: int
    done: bool
    q_d: Array | None


class Reference(ABC):
    """A task reference sampled once per control cycle.

    ``tracking`` references are functions of the reference clock τ (a circle, a
    sampled path): the controller may pause τ and regulate the current point
    (§3.4). Others (regulation, waypoints) ignore τ.
    """

    tracking: bool = False

    @abstractmethod
    def setpoint(self, tau: float, p: Array, quat: Array, t: float) -> Setpoint:
        """The setpoint at reference time ``tau``, given the EE position ``p``
        and orientation ``quat`` now (cycle time ``t``, for event records)."""

    def reset(self) -> None:  # noqa: B027 - optional hook
        """Return to the initial state (stateless references do nothing)."""

    @property
    def done(self) -> bool:
        """True once the task is complete (never, for an open-ended reference)."""
        return False

    def compiled(self) -> CompiledReference | None:
        """This reference for the compiled cycles, or None (it runs in Python only)."""
        return None

    def after_compiled(self, tau: float) -> None:  # noqa: B027 - optional hook
        """Catch up after compiled cycles whose last setpoint was at reference time
        ``tau`` (they never change the reference's state otherwise)."""
