"""Compare calibration estimates with a known truth: every solver on every set of
camera-frame positions (depth image, area models) from the same frames."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.calibration.covariance import PoseSigma, sigmas
from hri_tools.calibration.observations import Observations
from hri_tools.calibration.solution import Solution
from hri_tools.calibration.solvers import SOLVER_NAMES, pose_error, solve

Array = NDArray[np.float64]


@dataclass(frozen=True)
class TruthError:
    """One estimate against the truth: errors of T_bc (position mm, geodesic rotation
    deg) and of T_bd = T_bc T_cd (position mm), with the solver's diagnostics."""

    model: str
    solver: str
    position_mm: float
    rotation_deg: float
    position_bd_mm: float
    rms_mm: float
    n_inliers: int
    n_observations: int
    converged: bool
    sigma: PoseSigma | None

    def to_dict(self) -> dict[str, object]:
        """Plain JSON-able dictionary."""
        d: dict[str, object] = {
            "model": self.model, "solver": self.solver, "position_error_mm": self.position_mm,
            "rotation_error_deg": self.rotation_deg, "position_error_bd_mm": self.position_bd_mm,
            "rms_mm": self.rms_mm, "n_inliers": self.n_inliers,
            "n_observations": self.n_observations, "converged": self.converged}
        if self.sigma is not None:
            d["sigma_position_mm"] = self.sigma.position_mm.tolist()
            d["sigma_rotation_deg"] = self.sigma.rotation_deg.tolist()
        return d


def truth_error(sol: Solution, T_true: ArrayLike, T_cd: ArrayLike, model: str,
                n_observations: int) -> TruthError:
    """Errors of one solution against the true T_bc (and T_bd = T_bc T_cd)."""
    T_true = np.asarray(T_true, dtype=float)
    T_cd = np.asarray(T_cd, dtype=float)
    if sol.finite:
        dp, dr = pose_error(sol.T, T_true)
        dp_bd, _ = pose_error(sol.T @ T_cd, T_true @ T_cd)
    else:
        dp = dr = dp_bd = float("nan")
    return TruthError(model, sol.solver, 1000.0 * dp, float(np.degrees(dr)), 1000.0 * dp_bd,
                      sol.rms_mm, int(sol.inliers.sum()), n_observations, sol.converged,
                      None if sol.covariance is None else sigmas(sol.covariance))


def compare(models: Mapping[str, Observations], T_true: ArrayLike, T_cd: ArrayLike,
            solvers: Sequence[str] = SOLVER_NAMES, *, newton_start: ArrayLike | None = None,
            beta: float = 1.0, iterations: int = 50) -> list[TruthError]:
    """Every solver on every model's observations, against the truth (rows in the
    order models × solvers)."""
    rows = []
    for model, obs in models.items():
        for name in solvers:
            sol = solve(obs, name, newton_start=newton_start, beta=beta, iterations=iterations)
            rows.append(truth_error(sol, T_true, T_cd, model, len(obs)))
    return rows
