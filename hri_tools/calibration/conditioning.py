"""Is a set of calibration points good enough? N ≥ 3 and not (nearly) collinear (§4.1)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from hri_tools.calibration.errors import DegenerateGeometryError

MIN_POINTS = 3
MAX_CONDITION = 100.0
MIN_SPREAD = 1e-3  # m: RMS distance from the mean below which the target never moved


def spread_condition(points: ArrayLike) -> float:
    """σ₁/σ₂ of the centred points: ∞ for collinear points, large for nearly collinear."""
    P = np.asarray(points, dtype=float)
    s = np.linalg.svd(P - P.mean(axis=0), compute_uv=False)
    if s[0] == 0.0:
        return float("inf")
    return float(s[0] / s[1]) if s[1] > 1e-12 * s[0] else float("inf")


def check_points(points: ArrayLike, where: str = "observations",
                 min_points: int = MIN_POINTS, max_condition: float = MAX_CONDITION) -> float:
    """Raise :class:`DegenerateGeometryError` unless there are ≥ ``min_points`` points
    that spread (RMS ≥ 1 mm from their mean) with a spread condition number ≤
    ``max_condition``; return the condition number.

    Three non-collinear points fix the rotation (4.6); along a line the rotation
    about that line is free.
    """
    P = np.asarray(points, dtype=float)
    if len(P) < min_points:
        raise DegenerateGeometryError(f"{where}: {len(P)} usable observation(s); at least "
                                      f"{min_points} non-collinear are needed")
    cond = spread_condition(P)
    rms = float(np.sqrt(np.mean(np.sum((P - P.mean(axis=0)) ** 2, axis=1))))
    if rms < MIN_SPREAD:
        raise DegenerateGeometryError(f"{where}: target positions are all at one place (RMS "
                                      f"{1000.0 * rms:.3g} mm from their mean; degenerate, "
                                      f"condition number {cond:.3g}); move the target between "
                                      "observations")
    if cond > max_condition:
        kind = "collinear" if not np.isfinite(cond) else "nearly collinear"
        raise DegenerateGeometryError(f"{where}: target positions are {kind} (condition number "
                                      f"{cond:.3g} > {max_condition:g}); move the target "
                                      "off the line")
    return cond
