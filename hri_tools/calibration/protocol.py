"""The dissertation's calibration simulation (§4.1.1), repeated over seeded trials.

Setup (dissertation): true p_bc = [0.2, −2, 1] m, φ_bc = [0, 0, −π/2] rad (Euler
ZYX, so the camera looks along +y at the robot), 10 calibration points, noise
"of up to 5%" on the measured positions, 50 Newton iterations. It reports one
run: position-error norm ≈ 0.032 m and orientation-error norm ≈ 0.011 rad.

What the text leaves open, fixed here (and in docs/calibration.md):
- points: p_b uniform in the box x ∈ [−0.3, 0.7], y ∈ [−0.4, 0.4],
  z ∈ [0.6, 1.4] m (in front of the robot, 1.6-2.4 m from the camera, inside a
  Kinect's 57° × 43° view); p_b is exact (forward kinematics);
- noise: each camera-frame coordinate is scaled by (1 + u), u ~ U(−ε, ε)
  independently, ε = 0.05 ("up to 5%" of the measured value);
- Newton: β = 1 from x0 = 0, and from a random guess per trial (p ~ U(−3, 3)³ m,
  ζ, ψ ~ U(−π, π), ι ~ U(−π/2, π/2));
- robust: per-axis covariances of that noise model, diag(ε² p̃_c² / 3);
- orientation error as in the dissertation: ‖φ̂ − φ‖ (φ̂ = ZYX angles of R̂,
  differences wrapped to (−π, π]), and the geodesic angle ‖log(R̂ Rᵀ)‖;
- failure: a non-finite estimate or an error beyond 0.5 m or π/6 rad (gross:
  the noise alone stays far below). Error statistics are over the trials that
  did not fail; "not converged" (Newton's last step ≥ 1e-9, or LM at its
  iteration limit) is counted apart.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hri_tools.calibration import so3
from hri_tools.calibration.closed_form import solve_closed_form
from hri_tools.calibration.newton import solve_newton
from hri_tools.calibration.observations import Observations
from hri_tools.calibration.robust import RobustOptions, solve_robust
from hri_tools.calibration.solution import Solution
from hri_tools.geometry.transforms import euler_zyx_to_matrix, matrix_to_euler_zyx

Array = NDArray[np.float64]

NAME = "thesis-4.1.1"
TRUE_P = np.array([0.2, -2.0, 1.0])
TRUE_PHI = np.array([0.0, 0.0, -np.pi / 2])
POINTS = 10
NOISE = 0.05
ITERATIONS = 50
BOX_LOW = np.array([-0.3, -0.4, 0.6])
BOX_HIGH = np.array([0.7, 0.4, 1.4])
FAIL_POSITION = 0.5
FAIL_ROTATION = np.pi / 6
REPORTED = {"p_bc": [0.229, -2.008, 0.988], "phi_bc": [0.010, 0.003, -1.566],
            "position_error": 0.032, "orientation_error": 0.011}
"""The dissertation's single run (§4.1.1); its position error is printed in mm but the
scene makes it metres, like p_bc."""

SOLVERS = ("newton", "newton-random-start", "closed-form", "robust")


@dataclass(frozen=True)
class Trial:
    """One simulated calibration: exact p_b, noisy p_c, per-axis 1σ of the noise."""

    obs: Observations
    random_start: Array


def random_start(rng: np.random.Generator) -> Array:
    """A random Newton guess: p ~ U(−3, 3)³ m, ζ, ψ ~ U(−π, π), ι ~ U(−π/2, π/2)."""
    return np.r_[rng.uniform(-3.0, 3.0, 3), rng.uniform(-np.pi, np.pi),
                 rng.uniform(-np.pi / 2, np.pi / 2), rng.uniform(-np.pi, np.pi)]


def make_trial(rng: np.random.Generator, points: int = POINTS, noise: float = NOISE) -> Trial:
    """Draw the points, the noise and the random guess of one trial."""
    R = euler_zyx_to_matrix(TRUE_PHI)
    p_b = rng.uniform(BOX_LOW, BOX_HIGH, size=(points, 3))
    p_c = (p_b - TRUE_P) @ R
    noisy = p_c * (1.0 + rng.uniform(-noise, noise, size=p_c.shape))
    sd = np.maximum(noise * np.abs(noisy) / np.sqrt(3.0), 1e-6)
    cov = np.zeros((points, 3, 3))
    cov[:, [0, 1, 2], [0, 1, 2]] = sd**2
    return Trial(Observations(p_b, noisy, cov, source=NAME), random_start(rng))


def euler_error(R_hat: Array) -> float:
    """‖φ̂ − φ‖ with φ̂ the ZYX angles of R̂, differences wrapped (the dissertation's norm)."""
    if not np.all(np.isfinite(R_hat)):
        return float("nan")
    d = matrix_to_euler_zyx(R_hat) - TRUE_PHI
    return float(np.linalg.norm((d + np.pi) % (2 * np.pi) - np.pi))


@dataclass(frozen=True)
class SolverStats:
    """Errors of one solver over the trials it did not fail."""

    solver: str
    position_median: float
    position_p90: float
    euler_median: float
    euler_p90: float
    rotation_median: float
    rotation_p90: float
    failures: int
    not_converged: int


@dataclass(frozen=True)
class ProtocolResult:
    """All solvers over ``trials`` seeded trials; per-trial errors kept for plots."""

    trials: int
    seed: int
    points: int
    noise: float
    iterations: int
    beta: float
    stats: tuple[SolverStats, ...]
    position_errors: dict[str, Array] = field(compare=False)
    rotation_errors: dict[str, Array] = field(compare=False)
    failed: dict[str, NDArray[np.bool_]] = field(compare=False)
    euler_errors: dict[str, Array] = field(compare=False, default_factory=dict)
    newton_position: Array = field(compare=False, default_factory=lambda: np.zeros((0, 0)))
    newton_euler: Array = field(compare=False, default_factory=lambda: np.zeros((0, 0)))
    reported: dict[str, object] = field(default_factory=lambda: dict(REPORTED))

    def reported_percentile(self) -> dict[str, float]:
        """Where the dissertation's printed run falls among the Newton (x0 = 0) trials
        that did not fail: the percentage of them with an error at most the printed
        one, position (0.032 m) and orientation ‖φ̂ − φ‖ (0.011 rad)."""
        ok = ~self.failed["newton"]
        out = {}
        for key, data, ref in (("position", self.position_errors, REPORTED["position_error"]),
                               ("orientation", self.euler_errors,
                                REPORTED["orientation_error"])):
            v = data["newton"][ok]
            out[key] = float(100.0 * np.mean(v <= ref)) if len(v) else float("nan")
        return out


def _solve(name: str, trial: Trial, iterations: int, beta: float) -> Solution:
    if name == "newton":
        return solve_newton(trial.obs, np.zeros(6), beta=beta, iterations=iterations, check=False)
    if name == "newton-random-start":
        return solve_newton(trial.obs, trial.random_start, beta=beta, iterations=iterations,
                            check=False)
    if name == "closed-form":
        return solve_closed_form(trial.obs, check=False)
    return solve_robust(trial.obs, RobustOptions(), check=False)


def iteration_errors(sol: Solution, iterations: int) -> tuple[Array, Array]:
    """Fig. 4.2's curves for one Newton run: position-error norm ‖p_k − p‖ (m) and
    orientation-error norm ‖φ_k − φ‖ (rad, :func:`euler_error`) of every iterate
    k = 0 … ``iterations`` of (4.9); a run that stopped early keeps its last error."""
    hist = np.asarray(sol.history, dtype=float).reshape(-1, 6)
    pos = np.full(iterations + 1, np.nan)
    eul = np.full(iterations + 1, np.nan)
    for k, x in enumerate(hist[:iterations + 1]):
        if np.all(np.isfinite(x)):
            pos[k] = np.linalg.norm(x[:3] - TRUE_P)
            eul[k] = euler_error(euler_zyx_to_matrix(x[3:]))
    last = min(len(hist), iterations + 1) - 1
    pos[last + 1:] = pos[last]
    eul[last + 1:] = eul[last]
    return pos, eul


def _pct(x: Array, q: float) -> float:
    return float(np.percentile(x, q)) if len(x) else float("nan")


def run_protocol(trials: int = 100, seed: int = 0, *, points: int = POINTS,
                 noise: float = NOISE, iterations: int = ITERATIONS, beta: float = 1.0,
                 progress: Callable[[int, int], None] | None = None) -> ProtocolResult:
    """Run every solver of :data:`SOLVERS` on ``trials`` trials; trial t draws from
    ``default_rng([seed, t])``."""
    if trials < 1 or points < 3 or not 0 <= noise < 1:
        raise ValueError("need trials ≥ 1, points ≥ 3 and 0 ≤ noise < 1")
    R_true = euler_zyx_to_matrix(TRUE_PHI)
    pos = {s: np.full(trials, np.nan) for s in SOLVERS}
    eul = {s: np.full(trials, np.nan) for s in SOLVERS}
    rot = {s: np.full(trials, np.nan) for s in SOLVERS}
    failed = {s: np.zeros(trials, dtype=bool) for s in SOLVERS}
    unconv = {s: 0 for s in SOLVERS}
    curve_p = np.full((trials, iterations + 1), np.nan)
    curve_e = np.full((trials, iterations + 1), np.nan)
    for t in range(trials):
        trial = make_trial(np.random.default_rng([seed, t]), points, noise)
        for s in SOLVERS:
            sol = _solve(s, trial, iterations, beta)
            if s == "newton":
                curve_p[t], curve_e[t] = iteration_errors(sol, iterations)
            if sol.finite:
                pos[s][t] = np.linalg.norm(sol.p - TRUE_P)
                rot[s][t] = so3.angle(sol.R, R_true)
                eul[s][t] = euler_error(sol.R)
            unconv[s] += not sol.converged
            failed[s][t] = (not sol.finite or pos[s][t] > FAIL_POSITION
                            or rot[s][t] > FAIL_ROTATION)
        if progress is not None:
            progress(t + 1, trials)
    stats = []
    for s in SOLVERS:
        ok = ~failed[s]
        stats.append(SolverStats(s, _pct(pos[s][ok], 50), _pct(pos[s][ok], 90),
                                 _pct(eul[s][ok], 50), _pct(eul[s][ok], 90),
                                 _pct(rot[s][ok], 50), _pct(rot[s][ok], 90),
                                 int(failed[s].sum()), unconv[s]))
    return ProtocolResult(trials, seed, points, noise, iterations, beta, tuple(stats),
                          pos, rot, failed, eul, curve_p, curve_e)


def to_dict(result: ProtocolResult) -> dict[str, object]:
    """JSON-ready summary (no per-trial arrays)."""
    return {
        "protocol": NAME, "trials": result.trials, "seed": result.seed,
        "points": result.points, "noise": result.noise, "iterations": result.iterations,
        "beta": result.beta,
        "truth": {"p_bc": TRUE_P.tolist(), "phi_bc": TRUE_PHI.tolist()},
        "solvers": [s.__dict__ for s in result.stats],
        "dissertation": result.reported,
        **_percentile_json(result),
        "fig_4_2": _curves(result),
    }


def _percentile_json(result: ProtocolResult) -> dict[str, object]:
    """``dissertation_percentile`` for strict JSON: a percentile with no trial to
    rank against (every Newton trial failed) is null, and the reason is given."""
    pct = result.reported_percentile()
    out: dict[str, object] = {"dissertation_percentile": {
        k: (v if math.isfinite(v) else None) for k, v in pct.items()}}
    if not all(math.isfinite(v) for v in pct.values()):
        out["dissertation_percentile_reason"] = "every Newton (x0 = 0) trial failed"
    return out


def _curves(result: ProtocolResult) -> dict[str, object]:
    """Fig. 4.2 in numbers: per Newton iteration, the median and the 10th/90th
    percentiles over the trials that did not fail."""
    ok = ~result.failed["newton"]
    out: dict[str, object] = {"solver": "newton", "iteration": list(range(result.iterations + 1))}
    for key, c in (("position_error", result.newton_position),
                   ("orientation_error", result.newton_euler)):
        v = c[ok]
        out[key] = {q: (np.percentile(v, p, axis=0).tolist() if len(v) else [])
                    for q, p in (("p10", 10), ("median", 50), ("p90", 90))}
    return out
