"""Log I/O throughput: writing depth logs; reading them through the ``mcap`` library
(the peer: its reader plus rosbags' CDR deserializer) and through hri's compiled
chunk scan, on the same file in the same run.

    .venv/bin/python benchmarks/bench_logs.py            # 300 frames 640x480, 500 Hz joints
    .venv/bin/python benchmarks/bench_logs.py --smoke    # tiny, < 20 s

Depth frames are synthetic Kinect-like images (a floor plane and boxes, axial noise
σ_z(z) = 1.2 + 1.9 (z − 0.4)² mm, rounded to mm, 2 % holes); 15-joint states at
``--joint-hz`` (500 Hz by default) beside 30 Hz frames. Each timing is the best of
``--repeat`` interleaved rounds. The read rows decide which path hri takes
(docs/benchmarks.md, "read"): the compiled path is kept where it is >= 1.5x faster
than the library + rosbags row of the same work.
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
DEPTH = "/camera/depth/image_raw"
JOINTS = "/joint_states"
FRAME_NS = 33_333_333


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


def write_log(path: Path, frames: list[np.ndarray], n: int, joint_hz: int = 500,
              **kw: object) -> float:
    """Write ``n`` frames at 30 Hz (cycling ``frames``) with joint states at ``joint_hz``
    from before the first frame to after the last; returns seconds."""
    h, w = frames[0].shape
    cam = PinholeCamera(w, h, 575.8 * w / 640, 575.8 * h / 480, (w - 1) / 2, (h - 1) / 2)
    q = np.zeros(15)
    dt_j = 1_000_000_000 // joint_hz
    t0 = time.perf_counter()
    with LogWriter(path, {"source": "benchmark"}, **kw) as wr:  # type: ignore[arg-type]
        wr.write_camera_info(0, cam, "camera_depth_optical_frame", "/camera/depth/camera_info")
        tj = 0
        for k in range(n):
            t = 10_000_000 + k * FRAME_NS
            while tj <= t:
                q[:] = np.sin(tj * 1e-9 + np.arange(15))
                wr.write_joint_state(tj, NAMES, q)
                tj += dt_j
            wr.write_depth(t, frames[k % len(frames)])
        for _ in range(3):
            wr.write_joint_state(tj, NAMES, q)
            tj += dt_j
    return time.perf_counter() - t0


_TYPESTORE: list[object] = []


def typestore():  # type: ignore[no-untyped-def]
    """rosbags' ROS 2 typestore, made once (its deserializers are generated on first use,
    which the warm-up run below pays, not the timed rounds)."""
    if not _TYPESTORE:
        from rosbags.typesys import Stores, get_typestore

        _TYPESTORE.append(get_typestore(Stores.ROS2_HUMBLE))
    return _TYPESTORE[0]


def library_frames(path: Path) -> tuple[int, int]:
    """The peer of ``LogReader.frames``: the mcap library's reader over depth + joints,
    every message deserialized by rosbags (depth as an array); (frames, depth bytes)."""
    from mcap.reader import make_reader

    ts = typestore()
    n = nbytes = 0
    with open(path, "rb") as f:
        for schema, ch, m in make_reader(f).iter_messages(topics=[DEPTH, JOINTS]):
            msg = ts.deserialize_cdr(m.data, schema.name)
            if ch.topic == DEPTH:
                a = msg.data.view("<u2").reshape(msg.height, msg.width)
                n += 1
                nbytes += a.nbytes
    return n, nbytes


def library_joints(path: Path) -> tuple[int, int]:
    """The peer of ``LogReader.joint_states``: the mcap library's reader plus rosbags'
    deserializer, positions stacked; (messages, position bytes)."""
    from mcap.reader import make_reader

    ts = typestore()
    rows = []
    with open(path, "rb") as f:
        for schema, _ch, m in make_reader(f).iter_messages(topics=[JOINTS]):
            rows.append(ts.deserialize_cdr(m.data, schema.name).position)
    q = np.array(rows)
    return len(rows), q.nbytes


def ours(path: Path, validate_crcs: bool | None, joints: bool,
         compiled: bool = True) -> tuple[int, int]:
    """Frames via LogReader (interpolation when ``joints``); (frames, depth bytes)."""
    n = nbytes = matched = 0
    with LogReader(path, validate_crcs=validate_crcs, compiled=compiled) as r:
        for f in r.frames(joints_topic=JOINTS if joints else None):
            n += 1
            nbytes += f.depth_mm.nbytes
            matched += f.matched
    if joints and matched != n:
        raise SystemExit(f"benchmark log: {n - matched} frames unmatched")
    return n, nbytes


def our_joints(path: Path, compiled: bool) -> tuple[int, int]:
    """LogReader.joint_states; (messages, position bytes)."""
    with LogReader(path, compiled=compiled) as r:
        traj = r.joint_states(JOINTS)
    return len(traj), traj.position.nbytes


def rounds(cases: list[tuple[str, Callable[[], tuple[int, int]]]], repeat: int,
           sizes: dict[str, float]) -> list[dict[str, object]]:
    """Time every case ``repeat`` times, interleaved (so that load from other processes
    hits all cases alike); keep each case's best run. Cases of one work must agree on
    the item count."""
    best: dict[str, tuple[float, int, int]] = {}
    for _ in range(repeat):
        for label, fn in cases:
            t0 = time.perf_counter()
            n, nbytes = fn()
            dt = time.perf_counter() - t0
            if label in best and best[label][1] != n:
                raise SystemExit(f"{label}: {n} items, then {best[label][1]}")
            if label not in best or dt < best[label][0]:
                best[label] = (dt, n, nbytes)
    return [{"case": label, "seconds": best[label][0], "items": best[label][1],
             "items_per_s": best[label][1] / best[label][0],
             "MB_per_s": best[label][2] / best[label][0] / 1e6,
             "file_MB": sizes[label]} for label, _ in cases]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="tiny sizes (< 20 s)")
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--size", default="640x480", help="WxH of the depth image")
    ap.add_argument("--joint-hz", type=int, default=500, help="joint-state rate (Hz)")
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
                write_log(path, frames, args.frames, args.joint_hz, **kw)
                sizes[label] = path.stat().st_size / 1e6
                return args.frames, payload
            return run

        rows += rounds([(label, writer(label, kw)) for label, kw in writes], args.repeat,
                       sizes)
        write_log(path, frames, args.frames, args.joint_hz)  # the default format, read below
        size = path.stat().st_size / 1e6
        ours(path, None, True)  # compile the chunk scan, build rosbags' deserializers
        our_joints(path, True)
        library_frames(path)
        cases = [
            ("read frames: mcap library + rosbags (peer)", lambda: library_frames(path)),
            ("read frames: LogReader.frames, library path", lambda: ours(
                path, None, True, compiled=False)),
            ("read frames: LogReader.frames, compiled path", lambda: ours(path, None, True)),
            ("read frames: compiled path, + CRC32", lambda: ours(path, True, True)),
            ("read frames: compiled path, no joints", lambda: ours(path, None, False)),
            ("read joints: mcap library + rosbags (peer)", lambda: library_joints(path)),
            ("read joints: LogReader.joint_states, library path", lambda: our_joints(
                path, False)),
            ("read joints: LogReader.joint_states, compiled path", lambda: our_joints(
                path, True)),
        ]
        rows += rounds(cases, args.repeat, {label: size for label, _ in cases})
    peers = {"frames": next(r for r in rows if str(r["case"]).startswith("read frames")),
             "joints": next(r for r in rows if str(r["case"]).startswith("read joints"))}
    print(f"hri log benchmark: {args.frames} depth frames {w}x{h} uint16 "
          f"({payload / 1e6:.1f} MB payload), 15 joint states at {args.joint_hz} Hz, best of "
          f"{args.repeat}")
    print(f"{'case':<54} {'items/s':>10} {'MB/s':>8} {'file MB':>8} {'x peer':>7}")
    for r in rows:
        case = str(r["case"])
        kind = "frames" if case.startswith("read frames") else \
            "joints" if case.startswith("read joints") else None
        rel = f"{float(peers[kind]['seconds']) / float(r['seconds']):.2f}" if kind else ""
        print(f"{case:<54} {r['items_per_s']:>10.1f} {r['MB_per_s']:>8.1f} "
              f"{r['file_MB']:>8.1f} {rel:>7}")
    print("(x peer: how many times faster than the library + rosbags row of the same work; "
          "items are frames or joint messages)")
    if args.json:
        print(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
