"""Replay speed: a closed-loop 320×240 log replayed, × real time, split per stage.

Usage: .venv/bin/python benchmarks/bench_replay.py [--smoke] [--seconds S] [--log LOG]

Records (once, into a temporary folder) ``exp3`` in closed loop for S simulated
seconds (default 60) with the Kinect noise model, then replays it (filtering
included, one thread) with and without the ground-truth distance queries. The peer
row is a bare ``mcap`` iteration over the same file (decompression only): the
floor for any replay that reads the log.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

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
    args = ap.parse_args()
    seconds = 2.0 if args.smoke else args.seconds
    with tempfile.TemporaryDirectory() as tmp:
        log = args.log
        if log is None:
            from hri_tools.replay.closed_loop import record_closed_loop

            log = Path(tmp) / "exp3.mcap"
            record_closed_loop("exp3", log, duration=seconds, rgb=False, labels=False)
        replay_log(log, options=ReplayOptions(end=0.2))  # load the compiled kernels
        rows = []
        t_read = bare_read(log)
        for truth in (True, False):
            t0 = time.perf_counter()
            run = replay_log(log, options=ReplayOptions(ground_truth=truth))
            wall = time.perf_counter() - t0
            rows.append((truth, wall, run))
        sim_s = len(rows[0][2].q) * rows[0][2].dt
    print(f"# replay of a {sim_s:g} s closed-loop exp3 log, 320x240, "
          f"{len(rows[0][2].frames.t)} frames, 500 Hz control")
    print(f"# machine: {platform.machine()}, python {platform.python_version()}")
    print("| case | wall s | × real time |")
    print("| --- | ---: | ---: |")
    print(f"| peer: bare mcap iteration over the log | {t_read:.2f} | {sim_s / t_read:.1f} |")
    for truth, wall, _ in rows:
        label = "hri replay" + (" + ground-truth distances (20 Hz)" if truth else
                                ", no ground truth")
        print(f"| {label} | {wall:.2f} | {sim_s / wall:.1f} |")
    print()
    print("| stage (replay with ground truth) | wall s | ms per simulated s |")
    print("| --- | ---: | ---: |")
    for k, v in rows[0][2].timing.items():
        print(f"| {k} | {v:.3f} | {v / sim_s * 1e3:.1f} |")


if __name__ == "__main__":
    main()
