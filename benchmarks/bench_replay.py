"""Replay speed: a closed-loop 320×240 log replayed, × real time, split per stage.

Usage: .venv/bin/python benchmarks/bench_replay.py [--smoke] [--seconds S] [--log LOG]
       [--repeat N]

Records (once, into a temporary folder) ``exp3`` in closed loop for S simulated
seconds (default 60) with the Kinect noise model, then replays it (filtering
included, one thread) with and without the ground-truth distance queries, each
``--repeat`` times (default 3; the fastest run is reported, as ``timeit`` does: on
a shared machine the slower runs measure the other jobs). The peer row is a bare
``mcap`` iteration over the same file (decompression only, fastest of as many
runs): the floor for any replay that reads the log. The stage split is the fastest
run's, without ground truth, and with it for the ground-truth row.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from hri_tools.replay.run import ReplayOptions, replay_log


def bare_read(path: Path) -> float:
    from mcap.reader import make_reader

    t0 = time.perf_counter()
    with open(path, "rb") as f:
        for _ in make_reader(f).iter_messages():
            pass
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--log", type=Path, default=None, help="replay this log instead")
    ap.add_argument("--repeat", type=int, default=3, help="runs per case (fastest kept)")
    args = ap.parse_args()
    seconds = 2.0 if args.smoke else args.seconds
    repeat = 1 if args.smoke else max(1, args.repeat)
    with tempfile.TemporaryDirectory() as tmp:
        log = args.log
        if log is None:
            from hri_tools.replay.closed_loop import record_closed_loop

            log = Path(tmp) / "exp3.mcap"
            record_closed_loop("exp3", log, duration=seconds, rgb=False, labels=False)
        replay_log(log, options=ReplayOptions(end=0.2))  # load the compiled kernels
        rows = []
        t_read = min(bare_read(log) for _ in range(repeat))
        for truth in (True, False):
            best = None
            walls = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                run = replay_log(log, options=ReplayOptions(ground_truth=truth))
                wall = time.perf_counter() - t0
                walls.append(wall)
                if best is None or wall < best[0]:
                    best = (wall, run)
            assert best is not None
            rows.append((truth, *best, float(np.median(walls))))
        sim_s = len(rows[0][2].q) * rows[0][2].dt
    print(f"# replay of a {sim_s:g} s closed-loop exp3 log, 320x240, "
          f"{len(rows[0][2].frames.t)} frames, 500 Hz control; fastest of {repeat}")
    print(f"# machine: {platform.machine()}, python {platform.python_version()}")
    print("| case | wall s | × real time | × real time, median run |")
    print("| --- | ---: | ---: | ---: |")
    print(f"| peer: bare mcap iteration over the log | {t_read:.2f} | {sim_s / t_read:.1f} | |")
    for truth, wall, _, median in rows:
        label = "hri replay" + (" + ground-truth distances (20 Hz)" if truth else
                                ", no ground truth")
        print(f"| {label} | {wall:.2f} | {sim_s / wall:.1f} | {sim_s / median:.1f} |")
    print()
    print("| stage | wall s, no ground truth | ms per simulated s | ms per simulated s, "
          "with ground truth |")
    print("| --- | ---: | ---: | ---: |")
    plain, truthful = rows[1][2].timing, rows[0][2].timing
    for k, v in plain.items():
        print(f"| {k} | {v:.3f} | {v / sim_s * 1e3:.1f} | {truthful[k] / sim_s * 1e3:.1f} |")
    other = rows[1][1] - sum(plain.values())
    print(f"| other (loop, records, outputs) | {other:.3f} | {other / sim_s * 1e3:.1f} | "
          f"{(rows[0][1] - sum(truthful.values())) / sim_s * 1e3:.1f} |")


if __name__ == "__main__":
    main()
