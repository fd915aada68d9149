"""Calibration solve time for 10, 100 and 1000 observations, per solver, with peers.

Usage: .venv/bin/python benchmarks/bench_calibration.py [--smoke] [--repeats R] [--log LOG]

Data: the §4.1.1 geometry (camera at [0.2, −2, 1] m looking along +y), points in
the workspace box, Gaussian noise along the ray 6 mm and across it 1.5 mm, 10%
of the observations replaced by wrong detections (0.3 m off). Peers: scipy's
``Rotation.align_vectors`` (a Kabsch implementation) and
``scipy.optimize.least_squares`` (trust-region, Cauchy loss on the same whitened
residuals, from the closed form). The table gives ms per solve (median of R) and
the position error to the truth (mm) as an agreement check.

``--log LOG`` (e.g. fixtures/calibration.mcap) adds a second table: the time to turn
a calibration log into observations (read + detect + depth fits + FK), next to a
bare ``LogReader.images`` pass over the same RGB and depth topics (the peer: decoding
alone), median of R.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from collections.abc import Callable

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from hri_tools.calibration import Observations, so3, solve_closed_form, solve_newton, solve_robust
from hri_tools.calibration.covariance import whitened_residuals, whitening
from hri_tools.calibration.noise import ray_covariance
from hri_tools.geometry.transforms import euler_zyx_to_matrix

R_TRUE = euler_zyx_to_matrix([0.0, 0.0, -np.pi / 2])
P_TRUE = np.array([0.2, -2.0, 1.0])


def data(n: int, seed: int = 0) -> Observations:
    rng = np.random.default_rng([seed, n])
    p_b = rng.uniform([-0.3, -0.4, 0.6], [0.7, 0.4, 1.4], size=(n, 3))
    p_c = (p_b - P_TRUE) @ R_TRUE
    cov = ray_covariance(p_c, 0.006, 0.0015)
    p_c = p_c + np.einsum("nij,nj->ni", np.linalg.cholesky(cov), rng.normal(size=(n, 3)))
    bad = rng.choice(n, max(1, n // 10), replace=False)
    p_c[bad] += rng.choice([-0.3, 0.3], size=(len(bad), 3))
    return Observations(p_b, p_c, cov)


def scipy_kabsch(obs: Observations) -> tuple[np.ndarray, np.ndarray]:
    b, c = obs.p_base.mean(0), obs.p_cam.mean(0)
    rot, _ = Rotation.align_vectors(obs.p_base - b, obs.p_cam - c)
    R = rot.as_matrix()
    return R, b - R @ c


def scipy_robust(obs: Observations) -> tuple[np.ndarray, np.ndarray]:
    R0, p0 = scipy_kabsch(obs)
    L = whitening(obs.cov_cam, len(obs))

    def fun(x: np.ndarray) -> np.ndarray:
        return whitened_residuals(so3.exp(x[3:]) @ R0, x[:3], obs.p_base, obs.p_cam,
                                  L).ravel()

    r0 = fun(np.r_[p0, 0.0, 0.0, 0.0])
    scale = float(np.median(np.abs(r0))) / 0.6745
    sol = least_squares(fun, np.r_[p0, 0.0, 0.0, 0.0], loss="cauchy", f_scale=2.0 * scale,
                        method="trf")
    return so3.exp(sol.x[3:]) @ R0, sol.x[:3]


def _time(fn: Callable[[], tuple[np.ndarray, np.ndarray]], repeats: int
          ) -> tuple[float, float]:
    runs = []
    p = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        _, p = fn()
        runs.append(time.perf_counter() - t0)
    assert p is not None
    return statistics.median(runs) * 1e3, float(np.linalg.norm(p - P_TRUE)) * 1e3


def bench_log(path: str, repeats: int) -> None:
    """Seconds to read a calibration log into observations, with a decode-only peer."""
    from hri_tools.calibration.log_source import observations_from_log
    from hri_tools.logs import LogReader
    from hri_tools.logs import schemas as sch
    from hri_tools.robot import load_robot

    robot = load_robot()

    def decode_only() -> int:
        with LogReader(path) as r:
            return sum(1 for t in (sch.RGB_TOPIC, sch.DEPTH_TOPIC) if t in r.topics
                       for _ in r.images(t))

    def observations() -> int:
        return observations_from_log(path, robot).usable

    print(f"\n# calibration log {path}: seconds per run (median of {repeats})")
    print(f"| {'stage':<40} | {'s':>8} | {'frames':>7} |")
    print(f"| {'-' * 40} | {'-' * 7}: | {'-' * 6}: |")
    for name, fn in (("LogReader.images, RGB + depth (peer)", decode_only),
                     ("observations_from_log (default: depth)", observations)):
        runs, n = [], 0
        for _ in range(repeats):
            t0 = time.perf_counter()
            n = fn()
            runs.append(time.perf_counter() - t0)
        print(f"| {name:<40} | {statistics.median(runs):8.3f} | {n:7d} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true", help="tiny run for CI")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--log", default=None, help="also time reading this calibration log")
    args = ap.parse_args()
    sizes, repeats = ((10, 100), 2) if args.smoke else ((10, 100, 1000), args.repeats)

    def sol_rp(s):
        return s.R, s.p

    solvers: list[tuple[str, Callable[[Observations], tuple[np.ndarray, np.ndarray]]]] = [
        ("hri newton (4.9), 50 it.", lambda o: sol_rp(solve_newton(o, np.zeros(6)))),
        ("hri closed-form (SVD)", lambda o: sol_rp(solve_closed_form(o))),
        ("hri robust (LM + rejection)", lambda o: sol_rp(solve_robust(o))),
        ("scipy align_vectors", scipy_kabsch),
        ("scipy least_squares cauchy", scipy_robust),
    ]
    print(f"# calibration solve, 10% wrong detections, median of {repeats}; "
          "ms per solve (position error mm)")
    print(f"# machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"python {platform.python_version()}")
    head = " | ".join(f"{f'N = {n}':>18}" for n in sizes)
    print(f"| {'solver':<28} | {head} |")
    print(f"| {'-' * 28} | " + " | ".join(f"{'-' * 17}:" for _ in sizes) + " |")
    for name, fn in solvers:
        cells = []
        for n in sizes:
            obs = data(n)
            ms, err = _time(lambda fn=fn, obs=obs: fn(obs), repeats)
            cells.append(f"{ms:8.2f} ({err:6.1f})")
        print(f"| {name:<28} | " + " | ".join(f"{c:>18}" for c in cells) + " |")
    if args.log:
        bench_log(args.log, 1 if args.smoke else min(args.repeats, 3))


if __name__ == "__main__":
    main()
