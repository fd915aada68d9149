"""Pick a solver by name; compare an estimate with a known truth."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.calibration import so3
from hri_tools.calibration.closed_form import solve_closed_form
from hri_tools.calibration.newton import solve_newton
from hri_tools.calibration.observations import Observations
from hri_tools.calibration.robust import RobustOptions, solve_robust
from hri_tools.calibration.solution import Solution

Array = NDArray[np.float64]

SOLVER_NAMES = ("robust", "closed-form", "newton")


def solve(obs: Observations, solver: str = "robust", *, newton_start: ArrayLike | None = None,
          beta: float = 1.0, iterations: int = 50, robust: RobustOptions | None = None
          ) -> Solution:
    """Estimate T_bc with ``robust`` (default), ``closed-form`` or ``newton``
    ((4.9) from ``newton_start`` = [p_bc; φ_bc], default 0)."""
    if solver == "robust":
        return solve_robust(obs, robust)
    if solver == "closed-form":
        return solve_closed_form(obs)
    if solver == "newton":
        x0 = np.zeros(6) if newton_start is None else np.asarray(newton_start, dtype=float)
        return solve_newton(obs, x0, beta=beta, iterations=iterations)
    raise ValueError(f"unknown solver {solver!r} ({', '.join(SOLVER_NAMES)})")


def pose_error(T_est: ArrayLike, T_true: ArrayLike) -> tuple[float, float]:
    """(‖p̂ − p‖ [m], geodesic ‖log(R̂ Rᵀ)‖ [rad]) between two poses."""
    A = np.asarray(T_est, dtype=float)
    B = np.asarray(T_true, dtype=float)
    return float(np.linalg.norm(A[:3, 3] - B[:3, 3])), so3.angle(A[:3, :3], B[:3, :3])
