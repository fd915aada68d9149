"""Replay speed: a closed-loop 320×240 log replayed, × real time, split per stage.

Usage: .venv/bin/python benchmarks/bench_replay.py [--smoke] [--seconds S] [--log LOG]
       [--repeat N]

Records (once, into a temporary folder) ``exp3`` in closed loop for S simulated
seconds (default 60) with the Kinect noise model, then replays it (filtering
included, one thread) with the ground-truth distances (compiled, the default),
without them, and with pybullet's ``getClosestPoints`` as the ground truth (the
reference path, ``Plant.least_distances(..., method="pybullet")``), the three cases
interleaved, each ``--repeat`` times (default 3; the fastest run is reported, as
``timeit`` does: on a shared machine the slower runs measure the other jobs). The
ratio column divides each case's wall time by the no-ground-truth case's (fastest
by fastest, and median by median), and so does the CPU column (the least process
time, user + system, of each case: it moves less than the wall time when other jobs
share the cores). The "per round" column is the median over the rounds of each
round's own ratio (a case against the no-ground-truth run of the same round, a few
seconds apart): the steadiest of the three when the load of other jobs drifts
between rounds. The peer row is a bare ``mcap`` iteration over
the same file (decompression only, fastest of as many runs): the floor for any
replay that reads the log. The stage split is the fastest run's, without ground
truth, and with each ground truth.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from hri_tools.replay.run import ReplayOptions, replay_log
from hri_tools.sim.plant import Plant

#: (label, ground truth asked for, distance method)
CASES = (("hri replay + ground-truth distances (20 Hz)", True, "compiled"),
         ("hri replay, no ground truth", False, "compiled"),
         ("reference: ground truth by pybullet closest points (20 Hz)", True, "pybullet"))


def bare_read(path: Path) -> float:
    from mcap.reader import make_reader

    t0 = time.perf_counter()
    with open(path, "rb") as f:
        for _ in make_reader(f).iter_messages():
            pass
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true",
                    help="every case and table row once, on a 0.5 s log (tests)")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--log", type=Path, default=None, help="replay this log instead")
    ap.add_argument("--repeat", type=int, default=3, help="runs per case (fastest kept)")
    args = ap.parse_args()
    seconds = 0.5 if args.smoke else args.seconds
    repeat = 1 if args.smoke else max(1, args.repeat)
    with tempfile.TemporaryDirectory() as tmp:
        log = args.log
        if log is None:
            from hri_tools.replay.closed_loop import record_closed_loop

            log = Path(tmp) / "exp3.mcap"
            record_closed_loop("exp3", log, duration=seconds, rgb=False, labels=False)
        replay_log(log, options=ReplayOptions(end=0.2))  # load the compiled kernels
        t_read = min(bare_read(log) for _ in range(repeat))
        walls: dict[str, list[float]] = {c[0]: [] for c in CASES}
        cpus: dict[str, list[float]] = {c[0]: [] for c in CASES}
        best: dict[str, tuple[float, object]] = {}
        for _ in range(repeat):  # the cases interleaved: each round sees the same load
            for label, truth, method in CASES:
                with distance_method(method):
                    t0, c0 = time.perf_counter(), time.process_time()
                    run = replay_log(log, options=ReplayOptions(ground_truth=truth))
                    wall = time.perf_counter() - t0
                    cpus[label].append(time.process_time() - c0)
                walls[label].append(wall)
                if label not in best or wall < best[label][0]:
                    best[label] = (wall, run)
        first = best[CASES[0][0]][1]
        sim_s = len(first.q) * first.dt  # type: ignore[attr-defined]
        n_frames = len(first.frames.t)  # type: ignore[attr-defined]
    plain = CASES[1][0]
    print(f"# replay of a {sim_s:g} s closed-loop exp3 log, 320x240, "
          f"{n_frames} frames, 500 Hz control; fastest of {repeat}, cases interleaved")
    print(f"# machine: {platform.machine()}, python {platform.python_version()}, "
          f"load average {' '.join(f'{v:.2f}' for v in os.getloadavg())} at the end")
    print("| case | wall s | × real time | × real time, median run | wall / no ground truth "
          "(median runs) | wall / no ground truth, per round (median) | CPU s (least) "
          "| CPU / no ground truth |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    print(f"| peer: bare mcap iteration over the log | {t_read:.2f} | {sim_s / t_read:.1f} | "
          "| | | | |")
    for label, _, _ in CASES:
        wall, median = best[label][0], float(np.median(walls[label]))
        ratio = wall / best[plain][0]
        ratio_median = median / float(np.median(walls[plain]))
        per_round = float(np.median(np.array(walls[label]) / np.array(walls[plain])))
        cpu = min(cpus[label])
        print(f"| {label} | {wall:.2f} | {sim_s / wall:.1f} | {sim_s / median:.1f} | "
              f"{ratio:.2f}× ({ratio_median:.2f}×) | {per_round:.2f}× | {cpu:.2f} | "
              f"{cpu / min(cpus[plain]):.2f}× |")
    print()
    print("| stage | wall s, no ground truth | ms per simulated s | ms per simulated s, "
          "with ground truth | ms per simulated s, pybullet ground truth |")
    print("| --- | ---: | ---: | ---: | ---: |")
    timing = {label: best[label][1].timing for label, _, _ in CASES}  # type: ignore[attr-defined]
    for k, v in timing[plain].items():
        print(f"| {k} | {v:.3f} | {v / sim_s * 1e3:.1f} | "
              f"{timing[CASES[0][0]][k] / sim_s * 1e3:.1f} | "
              f"{timing[CASES[2][0]][k] / sim_s * 1e3:.1f} |")
    other = {label: best[label][0] - sum(timing[label].values()) for label, _, _ in CASES}
    print(f"| other (loop, records, outputs) | {other[plain]:.3f} | "
          f"{other[plain] / sim_s * 1e3:.1f} | {other[CASES[0][0]] / sim_s * 1e3:.1f} | "
          f"{other[CASES[2][0]] / sim_s * 1e3:.1f} |")


@contextlib.contextmanager
def distance_method(method: str) -> Iterator[None]:
    """Replays inside use ``Plant.least_distances(..., method=method)`` (the replay asks
    for the default; the reference case swaps it for the benchmark's duration: pybullet
    on every link × obstacle body, then the least)."""
    original = Plant.least_distances
    if method == "compiled":
        yield
        return

    def reference(self: Plant, links, max_distance: float = 5.0, *, method: str = method,
                  obstacle_poses=None, robot: bool = True):
        # pybullet reads the obstacles where a sync puts them, not obstacle_poses
        return original(self, links, max_distance, method=method, robot=robot)

    Plant.least_distances = reference  # type: ignore[method-assign]
    try:
        yield
    finally:
        Plant.least_distances = original  # type: ignore[method-assign]


if __name__ == "__main__":
    main()
