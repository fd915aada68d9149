"""Writing logs: our MCAP writer and CDR encoders against ``mcap.writer.Writer`` and
rosbags' serialiser, on the same messages, in one run.

    .venv/bin/python benchmarks/bench_write.py            # full size, best of 3
    .venv/bin/python benchmarks/bench_write.py --smoke    # tiny, a few seconds

Three streams as a log holds them: 300 640x480 16UC1 depth images (10 s at 30 Hz),
30000 ``JointState`` (60 s at 500 Hz; 15 joints, position, velocity, effort) and
1300 ``/tf`` messages of 21 links (13 s at 100 Hz: the /tf of ``replay.mcap`` for
``fixtures/exp1_closed_loop.mcap``). CDR: µs per message, from the numpy values to the
serialised bytes (rosbags: building the message object + ``serialize_cdr``, and
``serialize_cdr`` alone on prebuilt objects); every encoder's bytes are checked
equal first. Write: MB/s of message bytes into a file, zstd chunks of 4 MiB, with
the messages already encoded (the container alone, ours at zstd level 1 as
recorded and at level 3, the library's fixed level) and end to end (encoders +
container). Each timing is the best of ``--repeat`` interleaved rounds; then every
writer's file is read back with the ``mcap`` library and checked to hold the same
messages (log times and bytes) as rosbags' encoding. Depth frames are
``bench_logs``' synthetic Kinect-like images (30 distinct, cycled).
"""

from __future__ import annotations

import argparse
import platform
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_logs import synthetic_depth

from hri_tools.logs import LogWriter, cdr_tf
from hri_tools.logs import cdr_encode as enc
from hri_tools.logs import schemas as sch
from hri_tools.logs.cdr_encode import pose_rows
from hri_tools.logs.cdr_tf import TfLayout
from hri_tools.logs.mcap_write import ChunkedMcapWriter

NAMES = [f"joint_{i}" for i in range(15)]
LINKS = [f"link_{i}" for i in range(21)]
CHUNK = 4 * 1024 * 1024


def _rotations(n: int, rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    R = np.empty((n, 3, 3))
    R[:, 0] = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], 1)
    R[:, 1] = np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], 1)
    R[:, 2] = np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], 1)
    return R


def make_data(n_d: int, n_j: int, n_t: int, h: int, w: int, seed: int = 0) -> dict[str, Any]:
    """``n_d`` depth frames (30 Hz), ``n_j`` joint states (500 Hz), ``n_t`` TF messages
    (100 Hz)."""
    rng = np.random.default_rng(seed)
    distinct = synthetic_depth(min(n_d, 30), h, w, seed)  # bench_logs' Kinect-like frames
    depth = [distinct[k % len(distinct)] for k in range(n_d)]
    q = np.cumsum(rng.normal(0, 1e-3, (n_j, 3, len(NAMES))), axis=0)
    T = np.tile(np.eye(4), (n_t, len(LINKS), 1, 1))
    T[..., :3, :3] = _rotations(n_t * len(LINKS), rng).reshape(n_t, len(LINKS), 3, 3)
    T[..., :3, 3] = rng.uniform(-1, 1, (n_t, len(LINKS), 3))
    return {"depth": (np.arange(n_d) * 33_333_333 + 10**9, depth),
            "joints": (np.arange(n_j) * 2_000_000 + 10**9, q),
            "tf": (np.arange(n_t) * 10_000_000 + 10**9, T)}


# -- encoders: ours and rosbags' ------------------------------------------------------


def _ts():  # type: ignore[no-untyped-def]
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def _header(T: Any, ns: int, frame: str) -> Any:
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=int(ns) // 10**9, nanosec=int(ns) % 10**9),
        frame_id=frame)


def rosbags_objects(ts: Any, kind: str, data: Any) -> list[Any]:
    """The messages as rosbags objects, built from the same numpy values."""
    T = ts.types
    stamps, values = data
    if kind == "depth":
        return [T[sch.IMAGE](header=_header(T, t, sch.DEPTH_FRAME), height=a.shape[0],
                             width=a.shape[1], encoding="16UC1", is_bigendian=0,
                             step=2 * a.shape[1], data=a.reshape(-1).view(np.uint8))
                for t, a in zip(stamps, values, strict=True)]
    if kind == "joints":
        return [T[sch.JOINT_STATE](header=_header(T, t, ""), name=NAMES, position=v[0],
                                   velocity=v[1], effort=v[2])
                for t, v in zip(stamps, values, strict=True)]
    out = []
    for t, poses in zip(stamps, pose_rows(values), strict=True):
        trs = [T["geometry_msgs/msg/TransformStamped"](
            header=_header(T, t, sch.BASE_FRAME), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=p[0], y=p[1], z=p[2]),
                rotation=T["geometry_msgs/msg/Quaternion"](x=p[3], y=p[4], z=p[5], w=p[6])))
            for child, p in zip(LINKS, poses, strict=True)]
        out.append(T[sch.TF_MESSAGE](transforms=trs))
    return out


def rosbags_encode(ts: Any, kind: str, data: Any) -> list[bytes]:
    """rosbags end to end: build the objects, serialise them."""
    typ = {"depth": sch.IMAGE, "joints": sch.JOINT_STATE, "tf": sch.TF_MESSAGE}[kind]
    return [ts.serialize_cdr(m, typ) for m in rosbags_objects(ts, kind, data)]


def ours_encode(kind: str, data: Any) -> list[list[bytes | memoryview]]:
    """Our per-message encoders (the parts LogWriter copies into the chunk)."""
    stamps, values = data
    if kind == "depth":
        return [enc.image(int(t), sch.DEPTH_FRAME, a, "16UC1").parts
                for t, a in zip(stamps, values, strict=True)]
    if kind == "joints":
        names = enc.names(NAMES)
        return [enc.joint_state(int(t), names, v[0], v[1], v[2]).parts
                for t, v in zip(stamps, values, strict=True)]
    return [[cdr_tf.tf_message([int(t)] * len(LINKS),
                               [(sch.BASE_FRAME, c, T) for c, T in zip(LINKS, Ts, strict=True)])]
            for t, Ts in zip(stamps, values, strict=True)]


def ours_tf_batch(data: Any) -> np.ndarray:
    """All TF messages in one pass (:class:`TfLayout`), one row each."""
    stamps, values = data
    layout = TfLayout([(sch.BASE_FRAME, c) for c in LINKS])
    return layout.encode(np.repeat(np.asarray(stamps)[:, None], len(LINKS), 1),
                         pose_rows(values))


def _joined(parts: list) -> bytes:
    return b"".join(bytes(p) for p in parts)


# -- writers --------------------------------------------------------------------------


def write_library(path: Path, msgs: list[bytes], stamps: np.ndarray, typ: str) -> None:
    """``mcap.writer.Writer``, zstd (its fixed level), 4 MiB chunks."""
    from mcap.writer import CompressionType, Writer

    with path.open("wb") as f:
        w = Writer(f, chunk_size=CHUNK, compression=CompressionType.ZSTD)
        w.start(profile=sch.PROFILE, library="bench")
        sid = w.register_schema(typ, sch.SCHEMA_ENCODING, sch.SCHEMAS[typ].encode())
        cid = w.register_channel("/x", sch.MESSAGE_ENCODING, sid)
        for k, (m, t) in enumerate(zip(msgs, stamps.tolist(), strict=True)):
            w.add_message(cid, t, m, t, k + 1)
        w.finish()


def write_ours(path: Path, msgs: list[bytes], stamps: np.ndarray, typ: str,
               level: int = 1) -> None:
    """Our :class:`ChunkedMcapWriter`, zstd ``level``, 4 MiB chunks."""
    with path.open("wb", buffering=0) as f:
        w = ChunkedMcapWriter(f, profile=sch.PROFILE, library="bench", chunk_size=CHUNK,
                              compression_level=level)
        sid = w.register_schema(typ, sch.SCHEMA_ENCODING, sch.SCHEMAS[typ].encode())
        cid = w.register_channel("/x", sch.MESSAGE_ENCODING, sid)
        for k, (m, t) in enumerate(zip(msgs, stamps.tolist(), strict=True)):
            w.add_message(cid, t, t, [m], len(m), k + 1)
        w.finish()


def logwriter(path: Path, kind: str, data: Any) -> None:
    """End to end through :class:`LogWriter` (TF: :meth:`LogWriter.encode_tf_series`;
    ``tf-per-message``: :meth:`LogWriter.write_tf`, as ``replay.mcap`` was written)."""
    stamps, values = data
    with LogWriter(path, {}) as w:
        if kind == "tf-per-message":
            for t, Ts in zip(stamps.tolist(), values, strict=True):
                w.write_tf(t, [(sch.BASE_FRAME, c, T) for c, T in zip(LINKS, Ts, strict=True)])
        elif kind == "depth":
            for t, a in zip(stamps.tolist(), values, strict=True):
                w.write_depth(t, a)
        elif kind == "joints":
            for t, v in zip(stamps.tolist(), values, strict=True):
                w.write_joint_state(t, NAMES, v[0], v[1], effort=v[2])
        else:
            w.write_encoded(w.encode_tf_series(stamps, [(sch.BASE_FRAME, c) for c in LINKS],
                                               values))


def read_back(path: Path) -> list[tuple[int, bytes]]:
    """(log time, message bytes) of every message of ``path``, read by the ``mcap`` library."""
    from mcap.reader import make_reader

    with path.open("rb") as f:
        return [(m.log_time, bytes(m.data)) for _, _, m in make_reader(f).iter_messages()]


def best(cases: dict[str, Callable[[], object]], repeat: int) -> dict[str, float]:
    """Fastest of ``repeat`` interleaved rounds of every case, s."""
    times: dict[str, float] = {}
    for _ in range(repeat):
        for name, fn in cases.items():
            t0 = time.perf_counter()
            fn()
            times[name] = min(times.get(name, np.inf), time.perf_counter() - t0)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true", help="tiny data, one round")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    repeat = 1 if args.smoke else max(1, args.repeat)
    counts, (h, w) = ((10, 500, 100), (120, 160)) if args.smoke else \
        ((300, 30000, 1300), (480, 640))
    data = make_data(*counts, h, w)
    ts = _ts()
    types = {"depth": sch.IMAGE, "joints": sch.JOINT_STATE, "tf": sch.TF_MESSAGE}
    cdr_rows, write_rows = [], []
    with tempfile.TemporaryDirectory() as tmp:
        files = {name: Path(tmp) / f"{name}.mcap"
                 for name in ("lib", "o1", "o3", "lib-e2e", "lw", "lw-tf")}
        for kind, d in data.items():
            n = len(d[0])
            ref = [bytes(m) for m in rosbags_encode(ts, kind, d)]
            mine = [_joined(p) for p in ours_encode(kind, d)]
            assert mine == ref, f"{kind}: our CDR differs from rosbags'"
            if kind == "tf":
                assert [bytes(r) for r in ours_tf_batch(d)] == ref, "tf batch differs"
            objects = rosbags_objects(ts, kind, d)
            cases = {
                "rosbags: build objects + serialize_cdr": lambda k=kind, d=d:
                    rosbags_encode(ts, k, d),
                "rosbags: serialize_cdr of prebuilt objects": lambda k=kind, o=objects:
                    [ts.serialize_cdr(m, types[k]) for m in o],
                "ours: per message (cdr_encode, cdr_tf.tf_message)": lambda k=kind, d=d:
                    ours_encode(k, d),
            }
            if kind == "tf":
                cases["ours: all messages in one pass (cdr_tf)"] = lambda d=d: ours_tf_batch(d)
            times = {name: 1e6 * t / n for name, t in best(cases, repeat).items()}
            peer = times["rosbags: build objects + serialize_cdr"]
            cdr_rows += [(kind, name, t, peer / t) for name, t in times.items()]
            mb = sum(len(m) for m in ref) / 1e6
            wcases = {
                "mcap.writer.Writer, messages pre-encoded (peer)": lambda d=d, k=kind, r=ref:
                    write_library(files["lib"], r, d[0], types[k]),
                "ours ChunkedMcapWriter zstd-1, pre-encoded": lambda d=d, k=kind, r=ref:
                    write_ours(files["o1"], r, d[0], types[k]),
                "ours ChunkedMcapWriter zstd-3, pre-encoded": lambda d=d, k=kind, r=ref:
                    write_ours(files["o3"], r, d[0], types[k], level=3),
                "library end to end: rosbags + mcap.writer.Writer": lambda d=d, k=kind:
                    write_library(files["lib-e2e"],
                                  [bytes(m) for m in rosbags_encode(ts, k, d)], d[0], types[k]),
                "ours end to end: LogWriter": lambda d=d, k=kind: logwriter(files["lw"], k, d),
            }
            if kind == "tf":
                wcases["ours end to end: LogWriter.write_tf, per message"] = \
                    lambda d=d: logwriter(files["lw-tf"], "tf-per-message", d)
            wtimes = best(wcases, repeat)
            want = list(zip(d[0].tolist(), ref, strict=True))
            for name, path in files.items():  # every writer's file holds the same messages
                if path.exists():
                    assert read_back(path) == want, f"{kind}: {name} reads back differently"
                    path.unlink()
            peer_w = wtimes["mcap.writer.Writer, messages pre-encoded (peer)"]
            peer_e = wtimes["library end to end: rosbags + mcap.writer.Writer"]
            for name, t in wtimes.items():
                vs = peer_e / t if "end to end" in name else peer_w / t
                if kind == "tf" and name == "ours end to end: LogWriter":
                    name += ".encode_tf_series, write_encoded"
                write_rows.append((kind, name, n, mb / t, vs))
    from importlib.metadata import version

    print(f"hri write benchmark: {counts[0]} depth {w}x{h}, {counts[1]} joint states, "
          f"{counts[2]} tf of 21 links; best of {repeat}")
    print(f"# machine: {platform.machine()}, python {platform.python_version()}, "
          f"mcap {version('mcap')}, rosbags {version('rosbags')}")
    print("\n| CDR (stream) | encoder | µs / message | × vs rosbags end to end |")
    print("| --- | --- | ---: | ---: |")
    for kind, name, t, vs in cdr_rows:
        print(f"| cdr: {kind} | {name} | {t:.2f} | {vs:.2f} |")
    print("\n| write (stream) | writer | messages | MB/s | × vs peer |")
    print("| --- | --- | ---: | ---: | ---: |")
    for kind, name, n, mbs, vs in write_rows:
        print(f"| write: {kind} | {name} | {n} | {mbs:.1f} | {vs:.2f} |")


if __name__ == "__main__":
    main()
