"""One control cycle of the kinematic controller: hri vs a pink differential-IK step.

Usage: .venv/bin/python benchmarks/bench_control.py [--smoke] [--cycles N]

hri: ``Controller.step`` on the 8-joint chain (waist + left arm), pose task
(m = 6), every term on (joint-limit weight, link repulsion, EE repulsion,
Algorithm I, safety), with 0, 100 and 1000 obstacle points in a blob 0.35 m in
front of the end effector (all within ρ of it and within η_lim of several
links: the worst case, every term busy). The robot moves (θ ← θ + u dt) so the
weight's and Algorithm I's state change from cycle to cycle.

Peer: a pink (Pinocchio) differential-IK step on the same chain (one frame task
on the tool, position + orientation, configuration and velocity limits, QP
solved by daqp), without obstacles.

The table gives the median µs per cycle over ``cycles`` cycles (best median of
3 repeats), cycles per second and the factor over real time at 500 Hz.

The last rows run ``hri simulate``'s loop (``run_scenario``, sim5: circle,
links + EE, 3 point obstacles, ground-truth distances at 20 Hz) for
``--sim-seconds`` (default 60) of simulated time at 500 Hz, plant included, on
each plant of ``hri simulate --plant``: ``inner_loop`` (the default: the joint
velocity loop in closed form), ``pybullet`` (the same loop through pybullet's
inverse and forward dynamics) and ``kinematic``: wall time of the whole run
(set-up, the loop, stacking the records) per cycle, best of 3.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from hri_tools.config import ControllerConfig
from hri_tools.control import Controller, Regulation
from hri_tools.robot import URDF_PATH, load_robot
from hri_tools.robot.ik import solve_ik

P0 = np.array([0.816, 0.656, 1.337])
DT = 1.0 / 500.0


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "cpu"


def _median_us(samples: list[int]) -> float:
    return statistics.median(samples) / 1e3


def bench_hri(chain, segments, q0, n_points: int, cycles: int, repeats: int) -> float:
    rng = np.random.default_rng(n_points)
    blob = P0 + np.array([0.35, 0.0, 0.0]) + rng.normal(0.0, 0.08, (n_points, 3))
    best = float("inf")
    for _ in range(repeats):
        ctl = Controller(chain, segments, Regulation(P0 + np.array([0.0, -0.05, 0.02])),
                         ControllerConfig(task="pose"))
        q = q0.copy()
        samples = []
        for k in range(cycles):
            t0 = time.perf_counter_ns()
            u, _ = ctl.step(q, blob, k * DT, DT)
            samples.append(time.perf_counter_ns() - t0)
            q = q + u * DT
        best = min(best, _median_us(samples))
    return best


def bench_pink(chain, q0, cycles: int, repeats: int) -> tuple[str, float]:
    try:
        import pink
        import pinocchio as pin
        from pink.tasks import FrameTask
    except ImportError:
        return "pink (not installed)", float("nan")
    full = pin.buildModelFromUrdf(str(URDF_PATH))
    keep = set(chain.joint_names)
    lock = [full.getJointId(n) for n in full.names[1:] if n not in keep]
    model = pin.buildReducedModel(full, lock, pin.neutral(full))
    names = [model.names[i] for i in range(1, model.njoints)]
    q_start = np.array([q0[chain.joint_names.index(n)] for n in names])
    best = float("inf")
    for _ in range(repeats):
        conf = pink.Configuration(model, model.createData(), q_start.copy())
        task = FrameTask(chain.tip, position_cost=1.0, orientation_cost=1.0)
        target = conf.get_transform_frame_to_world(chain.tip).copy()
        target.translation = target.translation + np.array([0.0, -0.05, 0.02])
        task.set_target(target)
        samples = []
        for _k in range(cycles):
            t0 = time.perf_counter_ns()
            v = pink.solve_ik(conf, [task], DT, solver="daqp")
            conf.integrate_inplace(v, DT)
            samples.append(time.perf_counter_ns() - t0)
        best = min(best, _median_us(samples))
    return f"pink {pink.__version__} + daqp, no obstacles", best


def bench_simulation(plant: str, seconds: float, repeats: int = 1) -> tuple[str, float]:
    from hri_tools.replay.simulate import run_scenario

    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        run = run_scenario("sim5", avoidance=True, duration=seconds, plant=plant)
        best = min(best, (time.perf_counter() - t0) / len(run.records["t"]) * 1e6)
    return f"simulate sim5, {plant} plant, {seconds:g} s", best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true", help="tiny run for CI")
    ap.add_argument("--cycles", type=int, default=5000)
    ap.add_argument("--sim-seconds", type=float, default=60.0)
    args = ap.parse_args()
    cycles, repeats, sizes = (50, 1, (0, 10)) if args.smoke else (args.cycles, 3,
                                                                   (0, 100, 1000))
    robot = load_robot()
    chain = robot.chain("arm_left")
    q0 = solve_ik(chain, P0, np.zeros(chain.n)).q
    # compile every kernel before timing
    bench_hri(chain, robot.config.segments, q0, 5, 5, 1)
    rows = [(f"hri Controller.step, {n} points", bench_hri(chain, robot.config.segments, q0, n,
                                                             cycles, repeats))
            for n in sizes]
    rows.append(bench_pink(chain, q0, cycles, repeats))
    bench_simulation("inner_loop", 0.1)  # compile the plant's kernels before timing
    plants = ("inner_loop", "pybullet") if args.smoke else ("inner_loop", "pybullet", "kinematic")
    for plant in plants:
        rows.append(bench_simulation(plant, 0.2 if args.smoke else args.sim_seconds, repeats))
    print(f"# one control cycle, 8 joints, pose task (m = 6), {cycles} cycles, best median "
          f"of {repeats}")
    print(f"# machine: {platform.machine()}, {_cpu()}, python {platform.python_version()}")
    print(f"| {'implementation':<40} | {'µs / cycle':>10} | {'cycles / s':>10} | "
          f"{'× real time at 500 Hz':>21} |")
    print(f"| {'-' * 40} | {'-' * 10}: | {'-' * 10}: | {'-' * 21}: |")
    for name, us in rows:
        rate = 1e6 / us if us == us else float("nan")
        print(f"| {name:<40} | {us:>10.1f} | {rate:>10.0f} | {rate / 500.0:>21.1f} |")


if __name__ == "__main__":
    main()
