#!/usr/bin/env python
"""Benchmark ``hri record``: simulated seconds per wall-clock second.

    .venv/bin/python benchmarks/bench_record.py            # 4 s of exp3 per row
    .venv/bin/python benchmarks/bench_record.py --smoke    # every row once, tiny (tests)

Rows: ``record`` (plant at 500 Hz, Kinect at 30 Hz, logging) at 320x240 and
640x480, with and without RGB. Peers measured in the same run on the same
scene: the Kinect alone (render + noise + labels per frame) and a bare pybullet
``getCameraImage`` (ER_TINY_RENDERER) of the depth camera, as frames per
second; 30 frames/s is real time for the camera.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402

from hri_tools.sim.record import record  # noqa: E402
from hri_tools.sim.scenarios import load_scenario  # noqa: E402
from hri_tools.sim.scene import Scene  # noqa: E402

SCENARIO = "exp3"


def bench_record(duration: float, resolution: tuple[int, int], rgb: bool, tmp: Path
                 ) -> dict[str, float]:
    t0 = time.perf_counter()
    r = record(SCENARIO, tmp / f"b_{resolution[0]}_{rgb}.mcap", duration=duration,
               resolution=resolution, rgb=rgb)
    wall = time.perf_counter() - t0
    return {"sim_per_wall": duration / wall, "frames_per_s": r.frames / wall,
            "mb_per_sim_s": r.bytes / 1e6 / duration}


def bench_render(frames: int, resolution: tuple[int, int], rgb: bool) -> tuple[float, float]:
    """(Kinect.capture frames/s, bare getCameraImage frames/s) on the scenario's scene at 3 s."""
    sc = load_scenario(SCENARIO)
    scene = Scene(sc.build_obstacles(), world=sc.world, sensor=sc.sensor_config(),
                  resolution=resolution, rgb=rgb, mode="kinematic")
    scene.reset(sc.q0_vector(scene.plant.model))
    for o in scene.obstacles:
        o.update(3.0)
    k = scene.kinect
    t0 = time.perf_counter()
    for _ in range(frames):
        scene.capture()
    capture = frames / (time.perf_counter() - t0)
    p = scene.bullet.p
    cam = k.depth_camera
    t0 = time.perf_counter()
    for _ in range(frames):
        scene.bullet.call("getCameraImage", cam.width, cam.height, viewMatrix=k._depth_view,
                          projectionMatrix=k._depth_proj, renderer=p.ER_TINY_RENDERER,
                          flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX, shadow=0)
    bare = frames / (time.perf_counter() - t0)
    scene.close()
    return capture, bare


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true",
                    help="every row once, tiny: 0.04 s (2 camera frames) per row, 1 peer frame")
    ap.add_argument("--duration", type=float, default=4.0, help="simulated seconds per row")
    args = ap.parse_args(argv)
    duration = 0.04 if args.smoke else args.duration
    frames = 1 if args.smoke else 30
    table = Table(title=f"hri record ({SCENARIO}, {duration:g} s simulated per row)")
    for col in ("resolution", "rgb", "record: sim s / wall s", "record: frames/s",
                "log MB per sim s", "peer: Kinect.capture frames/s",
                "peer: bare getCameraImage frames/s"):
        table.add_column(col, justify="right")
    with tempfile.TemporaryDirectory() as tmp:
        for res in ((320, 240), (640, 480)):
            for rgb in (True, False):
                r = bench_record(duration, res, rgb, Path(tmp))
                cap, bare = bench_render(frames, res, rgb)
                table.add_row(f"{res[0]}x{res[1]}", "yes" if rgb else "no",
                              f"{r['sim_per_wall']:.2f}", f"{r['frames_per_s']:.1f}",
                              f"{r['mb_per_sim_s']:.2f}", f"{cap:.1f}", f"{bare:.1f}")
    Console(width=200).print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
