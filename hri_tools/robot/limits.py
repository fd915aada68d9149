"""Joint-limit checks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class LimitViolation:
    """A joint outside its position or velocity limit."""

    joint: str
    kind: str  # "position" or "velocity"
    value: float
    bound: float


def within_limits(q: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> NDArray[np.bool_]:
    """Per joint: lower ≤ q ≤ upper."""
    q = np.asarray(q, dtype=float)
    return (q >= np.asarray(lower)) & (q <= np.asarray(upper))


def limit_margin(q: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> Array:
    """Distance to the nearer limit as a fraction of the half-range: 1 at the
    centre, 0 at a limit, negative outside."""
    q = np.asarray(q, dtype=float)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    half = (hi - lo) / 2.0
    return (half - np.abs(q - (hi + lo) / 2.0)) / half


def violations(names: tuple[str, ...], q: ArrayLike, lower: ArrayLike, upper: ArrayLike,
               qdot: ArrayLike | None = None,
               vmax: ArrayLike | None = None) -> list[LimitViolation]:
    """Every position (and, if given, velocity) limit that ``q`` (``qdot``) breaks."""
    q = np.asarray(q, dtype=float)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    out = []
    for i, name in enumerate(names):
        if q[i] < lo[i]:
            out.append(LimitViolation(name, "position", float(q[i]), float(lo[i])))
        elif q[i] > hi[i]:
            out.append(LimitViolation(name, "position", float(q[i]), float(hi[i])))
    if qdot is not None and vmax is not None:
        qd = np.asarray(qdot, dtype=float)
        vm = np.asarray(vmax, dtype=float)
        for i, name in enumerate(names):
            if abs(qd[i]) > vm[i]:
                out.append(LimitViolation(name, "velocity", float(qd[i]), float(vm[i])))
    return out
