"""Log I/O throughput: writing depth logs, and reading depth frames with interpolated joint
states next to a bare ``mcap`` iteration over the same file, in the same run.

    .venv/bin/python benchmarks/bench_logs.py            # 300 frames 640x480
    .venv/bin/python benchmarks/bench_logs.py --smoke    # tiny, < 20 s

Depth frames are synthetic Kinect-like images (a floor plane and boxes, axial noise
σ_z(z) = 1.2 + 1.9 (z − 0.4)² mm, rounded to mm, 2 % holes); joint states at
100 Hz beside 30 Hz frames. Each timing is the best of ``--repeat`` interleaved rounds.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hri_tools.geometry import PinholeCamera
from hri_tools.logs import LogReader, LogWriter

NAMES = [f"joint_{i}" for i in range(15)]


def synthetic_depth(n: int, h: int, w: int, seed: int = 0) -> list[np.ndarray]:
    """``n`` distinct uint16 depth frames (mm)."""
    rng = np.random.default_rng(seed)
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    base = 1.5 + 2.0 * v / h + 0.2 * u / w  # a tilted floor, 1.5..3.7 m
    frames = []
    for k in range(n):
        z = base.copy()
        x0 = int((0.2 + 0.5 * (k % 30) / 30) * w)
        z[h // 4:h // 2, x0:x0 + w // 6] = 1.1 + 0.01 * k % 0.5
        sigma = 0.0012 + 0.0019 * (z - 0.4) ** 2
        mm = np.rint((z + rng.normal(0.0, 1.0, z.shape) * sigma) * 1000.0)
        mm[rng.random(z.shape) < 0.02] = 0
        frames.append(mm.astype(np.uint16))
    return frames


def write_log(path: Path, frames: list[np.ndarray], n: int, **kw: object) -> float:
    """Write ``n`` frames (cycling ``frames``) with joint states; returns seconds."""
    h, w = frames[0].shape
    cam = PinholeCamera(w, h, 575.8 * w / 640, 575.8 * h / 480, (w - 1) / 2, (h - 1) / 2)
    q = np.zeros(15)
    t0 = time.perf_counter()
    with LogWriter(path, {"source": "benchmark"}, **kw) as wr:  # type: ignore[arg-type]
        wr.write_camera_info(0, cam, "camera_depth_optical_frame", "/camera/depth/camera_info")
        for k in range(n):
            t = k * 33_333_333
            for j in range(3 if k else 4):
                tj = t + (j - (0 if k else 1)) * 10_000_000
                if tj >= 0:
                    q[:] = np.sin(tj * 1e-9 + np.arange(15))
                    wr.write_joint_state(tj, NAMES, q)
            wr.write_depth(t, frames[k % len(frames)])
        wr.write_joint_state(n * 33_333_333, NAMES, q)
    return time.perf_counter() - t0


def bare_mcap(path: Path, topics: list[str]) -> tuple[int, int]:
    """Iterate the topics with the plain ``mcap`` reader; (depth messages, depth bytes)."""
    from mcap.reader import make_reader

    n = nbytes = 0
    with open(path, "rb") as f:
        for _s, ch, m in make_reader(f).iter_messages(topics=topics):
            if ch.topic == "/camera/depth/image_raw":
                n += 1
                nbytes += len(m.data)
    return n, nbytes


def ours(path: Path, validate_crcs: bool | None, joints: bool) -> tuple[int, int]:
    """Frames via LogReader (interpolation when ``joints``); (frames, depth bytes)."""
    n = nbytes = matched = 0
    with LogReader(path, validate_crcs=validate_crcs) as r:
        for f in r.frames(joints_topic="/joint_states" if joints else None):
            n += 1
            nbytes += f.depth_mm.nbytes
            matched += f.matched
    if joints and matched != n:
        raise SystemExit(f"benchmark log: {n - matched} frames unmatched")
    return n, nbytes


def rounds(cases: list[tuple[str, Callable[[], tuple[int, int]]]], repeat: int,
           n_frames: int, sizes: dict[str, float]) -> list[dict[str, object]]:
    """Time every case ``repeat`` times, interleaved (so that load from other processes
    hits all cases alike); keep each case's best run."""
    best: dict[str, tuple[float, int, int]] = {}
    for _ in range(repeat):
        for label, fn in cases:
            t0 = time.perf_counter()
            n, nbytes = fn()
            dt = time.perf_counter() - t0
            if n != n_frames:
                raise SystemExit(f"{label}: {n} frames, expected {n_frames}")
            if label not in best or dt < best[label][0]:
                best[label] = (dt, n, nbytes)
    return [{"case": label, "seconds": best[label][0], "frames_per_s": best[label][1]
             / best[label][0], "MB_per_s": best[label][2] / best[label][0] / 1e6,
             "file_MB": sizes[label]} for label, _ in cases]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="tiny sizes (< 20 s)")
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--size", default="640x480", help="WxH of the depth image")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true", help="print JSON rows too")
    args = ap.parse_args(argv)
    if args.smoke:
        args.frames, args.size, args.repeat = 30, "160x120", 1
    w, h = (int(x) for x in args.size.split("x"))
    frames = synthetic_depth(min(args.frames, 60), h, w)
    payload = args.frames * frames[0].nbytes
    rows: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        writes = [("write: LogWriter zstd-1 (default, inline)", {}),
                  ("write: LogWriter zstd-1, background thread", {"background": True}),
                  ("write: LogWriter lz4, inline", {"compression": "lz4"})]
        sizes: dict[str, float] = {}

        def writer(label: str, kw: dict) -> Callable[[], tuple[int, int]]:
            def run() -> tuple[int, int]:
                write_log(path, frames, args.frames, **kw)
                sizes[label] = path.stat().st_size / 1e6
                return args.frames, payload
            return run

        rows += rounds([(label, writer(label, kw)) for label, kw in writes], args.repeat,
                       args.frames, sizes)
        write_log(path, frames, args.frames)  # the default format, read below
        size = path.stat().st_size / 1e6
        cases = [
            ("read: bare mcap iter_messages, depth topic", lambda: bare_mcap(
                path, ["/camera/depth/image_raw"])),
            ("read: bare mcap iter_messages, depth + joints", lambda: bare_mcap(
                path, ["/camera/depth/image_raw", "/joint_states"])),
            ("read: LogReader.frames + interpolation (default checks)", lambda: ours(
                path, None, True)),
            ("read: LogReader.frames + interpolation, + CRC32", lambda: ours(
                path, True, True)),
            ("read: LogReader.frames, no joints (default checks)", lambda: ours(
                path, None, False)),
        ]
        rows += rounds(cases, args.repeat, args.frames, {label: size for label, _ in cases})
    bare = rows[3]["seconds"]
    print(f"hri log benchmark: {args.frames} depth frames {w}x{h} uint16 "
          f"({payload / 1e6:.1f} MB payload), joint states 100 Hz, best of {args.repeat}")
    print(f"{'case':<56} {'frames/s':>9} {'MB/s':>8} {'file MB':>8} {'vs bare':>8}")
    for r in rows:
        rel = f"{float(r['seconds']) / float(bare):.2f}x" if str(r["case"]).startswith(
            "read") else ""
        print(f"{r['case']:<56} {r['frames_per_s']:>9.1f} {r['MB_per_s']:>8.1f} "
              f"{r['file_MB']:>8.1f} {rel:>8}")
    print("(vs bare: time relative to the bare mcap iteration of the depth topic alone)")
    if args.json:
        print(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
