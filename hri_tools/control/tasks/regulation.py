"""Regulation: a constant setpoint (ṗ_d = 0, ω_d = 0)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from hri_tools.control.errors import ControlInputError
from hri_tools.control.tasks.base import (
    REF_REGULATION,
    Array,
    CompiledReference,
    Reference,
    Setpoint,
)


def _vec3(v: ArrayLike, what: str) -> Array:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ControlInputError(f"{what}: expected 3 finite numbers, got {v!r}")
    return a


def _quat(v: ArrayLike | None, what: str) -> Array | None:
    if v is None:
        return None
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a)) if a.shape == (4,) else 0.0
    if a.shape != (4,) or not np.isfinite(n) or n == 0.0:
        raise ControlInputError(f"{what}: expected a quaternion (w, x, y, z), got {v!r}")
    return a / n


class Regulation(Reference):
    """Hold p_d (and q_d; None = the first cycle's orientation)."""

    tracking = False

    def __init__(self, p_d: ArrayLike, q_d: ArrayLike | None = None) -> None:
        self.p_d = _vec3(p_d, "regulation p_d")
        self.q_d = _quat(q_d, "regulation q_d")
        self._sp = Setpoint(self.p_d, np.zeros(3), self.q_d, None)

    def setpoint(self, tau: float, p: Array, quat: Array, t: float) -> Setpoint:
        """The constant setpoint."""
        return self._sp

    def compiled(self) -> CompiledReference:
        """The setpoint for the compiled cycles."""
        return CompiledReference(REF_REGULATION, np.zeros(0), self.p_d.reshape(1, 3), 0, False,
                                 self.q_d)
