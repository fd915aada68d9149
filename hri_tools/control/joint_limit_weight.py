"""Joint-limit weight W(θ) of the weighted pseudo-inverse, eqs. (3.8)-(3.11).

W is diagonal: W_ii = 1 + |∂H/∂θ_i| while joint i moves toward a limit (the
magnitude of the gradient grows), W_ii = 1 while it moves away (3.11). The
switch compares with the previous cycle, so :class:`JointLimitWeight` keeps the
previous |∂H/∂θ|.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hri_tools.control.errors import ControlInputError

Array = NDArray[np.float64]


def limit_potential(theta: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> float:
    """H(θ) = Σ_i (θ_max − θ_min)² / (4 (θ_max − θ_i)(θ_i − θ_min)), eq. (3.9)."""
    th = np.asarray(theta, dtype=float)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    return float(np.sum((hi - lo) ** 2 / (4.0 * (hi - th) * (th - lo))))


@njit(cache=True)
def limit_gradient(theta: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """∂H/∂θ_i = (θ_max − θ_min)² (2θ_i − θ_max − θ_min) / (4 (θ_i − θ_max)² (θ_i − θ_min)²),
    eq. (3.10), for 1-D float arrays of equal length."""
    n = theta.shape[0]
    out = np.empty(n)
    for i in range(n):
        th, lo, hi = theta[i], lower[i], upper[i]
        r = hi - lo
        a = th - hi
        b = th - lo
        out[i] = r * r * (2.0 * th - hi - lo) / (4.0 * a * a * b * b)
    return out


def static_weight(theta: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> Array:
    """Diagonal of W without the moving-away switch: W_ii = 1 + |∂H/∂θ_i|, eq. (3.8)."""
    th = np.ascontiguousarray(theta, dtype=float)
    return 1.0 + np.abs(limit_gradient(th, np.ascontiguousarray(lower, dtype=float),
                                       np.ascontiguousarray(upper, dtype=float)))


@njit(cache=True)
def _switched_weight(th: np.ndarray, lo: np.ndarray, hi: np.ndarray, prev: np.ndarray,
                     first: bool) -> np.ndarray:
    """W's diagonal by (3.11); updates ``prev`` (|∂H/∂θ|) in place. A joint
    outside the open range (lo, hi) gets +inf."""
    n = th.shape[0]
    w = np.empty(n)
    grad = limit_gradient(th, lo, hi)
    for i in range(n):
        g = abs(grad[i]) if lo[i] < th[i] < hi[i] else np.inf
        w[i] = 1.0 + g if (first or g >= prev[i]) else 1.0
        prev[i] = g
    return w


class JointLimitWeight:
    """The diagonal weight W(θ) with the moving-away switch, eq. (3.11).

    ``update(θ)`` returns W's diagonal: 1 + |∂H/∂θ_i| where Δ|∂H/∂θ_i| ≥ 0 since
    the previous call, 1 where it shrank. On the first call (no previous value)
    every joint counts as approaching, the conservative choice. Outside the
    open range (lower, upper) the weight is +inf: that joint is frozen.
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike) -> None:
        self.lower = np.ascontiguousarray(lower, dtype=float).copy()
        self.upper = np.ascontiguousarray(upper, dtype=float).copy()
        if self.lower.shape != self.upper.shape or self.lower.ndim != 1:
            raise ControlInputError("joint-limit weight: lower and upper must be equal-length "
                                    "vectors")
        if not np.all(self.upper > self.lower):
            i = int(np.argmin(self.upper - self.lower))
            raise ControlInputError(f"joint-limit weight: joint {i} has upper ≤ lower")
        self._prev = np.zeros(self.lower.shape)
        self._first = True

    def reset(self) -> None:
        """Forget the previous gradient (the next call counts as a first call)."""
        self._first = True

    def update(self, theta: ArrayLike) -> Array:
        """W's diagonal at ``theta`` (3.11), remembering |∂H/∂θ| for the next call."""
        th = np.ascontiguousarray(theta, dtype=float)
        if th.shape != self.lower.shape:
            raise ControlInputError(f"joint-limit weight: expected {self.lower.shape[0]} "
                                    f"joint values, got {th.shape}")
        w = _switched_weight(th, self.lower, self.upper, self._prev, self._first)
        self._first = False
        return w


@njit(cache=True)
def near_limit(theta: np.ndarray, lower: np.ndarray, upper: np.ndarray, margin: float) -> bool:
    """True if some joint is within ``margin`` × its half-range of a limit."""
    for i in range(theta.shape[0]):
        room = margin * 0.5 * (upper[i] - lower[i])
        if theta[i] < lower[i] + room or theta[i] > upper[i] - room:
            return True
    return False
