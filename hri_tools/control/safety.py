"""Safety layer of a control cycle: the manipulability stop (3.39), scaling the
whole u to the joint velocity limits and to the position limits, and the
NaN/inf check."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numba import njit
from numpy.typing import ArrayLike


@njit(cache=True)
def manipulability(J: np.ndarray) -> float:
    """w(θ) = sqrt(det(J Jᵀ)), eq. (3.39), of the task Jacobian (m×n)."""
    d = np.linalg.det(J @ J.T)
    return math.sqrt(d) if d > 0.0 else 0.0


@njit(cache=True)
def velocity_scale(u: np.ndarray, v_limit: np.ndarray) -> float:
    """The largest s ∈ [0, 1] with |s u_i| ≤ v_limit_i for every joint.

    Scaling the whole u by s keeps its direction (and so the direction of the
    end-effector velocity J u), unlike clipping joints one by one.
    """
    s = 1.0
    for i in range(u.shape[0]):
        a = abs(u[i])
        if a > v_limit[i]:
            s = min(s, v_limit[i] / a)
    return s


@njit(cache=True)
def position_scale(theta: np.ndarray, u: np.ndarray, dt: float, lower: np.ndarray,
                   upper: np.ndarray) -> float:
    """The largest s ∈ [0, 1] such that no joint inside its range covers more
    than half of its remaining room to a limit in this step (θ + s u dt).

    An extra guard, not in the dissertation: the weight W slows joints near a
    limit, but a discrete step can still cross it. Taking at most half the room
    keeps every joint strictly inside, where W stays finite.
    """
    s = 1.0
    for i in range(theta.shape[0]):
        step = u[i] * dt
        if step > 0.0 and theta[i] <= upper[i]:
            room = upper[i] - theta[i]
            if step > 0.5 * room:
                s = min(s, 0.5 * room / step)
        elif step < 0.0 and theta[i] >= lower[i]:
            room = theta[i] - lower[i]
            if -step > 0.5 * room:
                s = min(s, 0.5 * room / -step)
    return max(s, 0.0)


def first_non_finite(values: Mapping[str, ArrayLike | float]) -> str | None:
    """Name of the first entry of ``values`` holding a NaN or an infinity, else None."""
    for name, v in values.items():
        if not np.all(np.isfinite(v)):
            return name
    return None
