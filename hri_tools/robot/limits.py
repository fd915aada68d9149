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


#: How far past a URDF position limit a logged joint value may lie before it is refused
#: as not a reading of this robot: 10 % of the joint's range plus 0.1 (rad or m). Encoders
#: read slightly past soft limits; a value beyond this is a wrong robot, unit or topic.
SANE_RANGE_FRACTION = 0.1
SANE_ABSOLUTE_MARGIN = 0.1


def sane_bounds(lower: ArrayLike, upper: ArrayLike) -> tuple[Array, Array]:
    """Per joint, the widest logged value accepted: the limits widened by
    ``SANE_RANGE_FRACTION`` of the range plus ``SANE_ABSOLUTE_MARGIN``; ±inf for a
    joint without finite limits (continuous)."""
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    limited = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
    margin = np.where(limited, SANE_RANGE_FRACTION * (hi - lo) + SANE_ABSOLUTE_MARGIN, 0.0)
    return (np.where(limited, lo - margin, -np.inf), np.where(limited, hi + margin, np.inf))


def insane_joints(names: tuple[str, ...], q: ArrayLike, lower: ArrayLike,
                  upper: ArrayLike) -> list[LimitViolation]:
    """Every joint whose logged value is non-finite or outside :func:`sane_bounds`
    (``bound`` is the widened limit it passed, NaN for a non-finite value)."""
    q = np.asarray(q, dtype=float)
    lo, hi = sane_bounds(lower, upper)
    out = []
    for i, name in enumerate(names):
        if not np.isfinite(q[i]):
            out.append(LimitViolation(name, "position", float(q[i]), float("nan")))
        elif q[i] < lo[i]:
            out.append(LimitViolation(name, "position", float(q[i]), float(lo[i])))
        elif q[i] > hi[i]:
            out.append(LimitViolation(name, "position", float(q[i]), float(hi[i])))
    return out
