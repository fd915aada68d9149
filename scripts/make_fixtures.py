#!/usr/bin/env python
"""Regenerate every fixture log in ``fixtures/`` from the bundled scenarios.

    .venv/bin/python scripts/make_fixtures.py            # all fixtures
    .venv/bin/python scripts/make_fixtures.py --check    # regenerate in a temp dir, compare
    .venv/bin/python scripts/make_fixtures.py --doc-images  # also docs/img/simulation_*.png

Each fixture is ``hri record`` of one scenario at 320x240 with RGB, a fixed seed
and duration (the table below), so the same code gives the same messages on the
same kind of CPU; the test ``tests/sim/test_sim_fixtures.py`` checks one of them.
On another CPU pybullet's dynamics and numpy's SIMD and BLAS kernels round
differently: ``--check`` then accepts float64 fields within ``FLOAT_RTOL`` (and,
for the closed-loop fixtures, whose controller sees the depth frames, a few
silhouette pixels and joint positions within ``CLOSED_LOOP_DQ``), and prints
how far each fixture is from the committed one.

The closed-loop fixtures ``exp1..exp3_closed_loop.mcap`` are ``hri record
--controller`` of the experiments: the controller in the loop, seeing the world
through the synthetic Kinect and the sphere filter; joint states at 500 Hz. To
stay a few MB each they carry no RGB, no label image and exact (noise-free)
depth; ``scripts/make_experiments.py`` records the same runs with sensor noise.

``panda_approach.mcap`` is a log of another robot (``hri_tools.sim.urdf_log``): the
Franka Panda of ``pybullet_data`` held at its ready pose while a sphere approaches
its hand; ``panda.yaml`` beside it is the Panda's profile from ``hri robot shapes``,
its URDF named ``pybullet_data:franka_panda/panda.urdf`` (any machine), with the
filter's padding and a ``task`` section (``--check`` compares its text too).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from hri_tools.sim.record import record  # noqa: E402

#: file name → (scenario, duration in s or None for the scenario's, seed)
FIXTURES: dict[str, tuple[str, float | None, int]] = {
    "calibration.mcap": ("calibration", None, 0),       # 10 target poses, pauses
    "operator_approach.mcap": ("exp3", 4.0, 0),         # operator walks up to the moving arm
    "static_obstacles.mcap": ("sim1", 3.0, 0),          # static (and one moving) point obstacles
}


#: closed-loop fixtures: file name → scenario
CLOSED_LOOP: dict[str, str] = {
    "exp1_closed_loop.mcap": "exp1",
    "exp2_closed_loop.mcap": "exp2",
    "exp3_closed_loop.mcap": "exp3",
}


#: logs of another robot (``hri_tools.sim.urdf_log``): file name → its profile, written
#: beside it (the Franka Panda of pybullet_data, fitted by ``hri robot shapes``)
URDF_LOGS: dict[str, str] = {
    "panda_approach.mcap": "panda.yaml",  # a sphere approaches the held Panda's hand
}
PANDA_URDF = "pybullet_data:franka_panda/panda.urdf"
#: the sections added to the fitted profile: the filter's padding for the Kinect's noise
#: (with none, noisy edge pixels of the arm are left as obstacles), and the task (a log
#: of urdf_log records none)
PANDA_EXTRA = """\
# added by scripts/make_fixtures.py: the filter pads every fitted radius by 1 cm, for the
# Kinect's depth noise (a few mm at 1 m); the task `hri replay` runs when neither --task
# nor the log gives one: regulate the grasp target's position at the start pose
filter: {padding: 0.01}
task: {type: regulation, control: position}
"""


def panda_profile(out: Path) -> Path:
    """``hri robot shapes`` of the Panda into ``out``, its URDF named portably (the
    ``pybullet_data:`` prefix), with :data:`PANDA_EXTRA`."""
    from hri_tools.atomic import write_text
    from hri_tools.config_rules import expand_urdf
    from hri_tools.robot import load_urdf
    from hri_tools.robot.profile import checked_profile_yaml
    from hri_tools.robot.shape_fit import fit_robot

    urdf = expand_urdf(PANDA_URDF)
    fit = fit_robot(urdf)
    text = checked_profile_yaml(fit, load_urdf(urdf), "hri robot shapes panda.urdf")
    line = f"  urdf: {Path(urdf).resolve()}\n"
    if line not in text:  # pragma: no cover - the profile's layout changed
        raise SystemExit(f"{out.name}: no line {line.strip()!r} in the profile")
    write_text(out, text.replace(line, f"  urdf: {PANDA_URDF}\n") + PANDA_EXTRA)
    return out


def panda_approach(path: Path, profile: Path) -> Path:
    """The Panda at its ready pose, a sphere (r = 5 cm) approaching its hand for 4 s
    (from 0.65 m to 0.10 m of the grasp target), 320×240 depth at 15 Hz with the
    Kinect's noise (seed 0), joint states at 100 Hz."""
    from hri_tools import config
    from hri_tools.sim.urdf_log import CameraSpec, SphereObstacle, record_urdf_log

    q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02, 0.02]
    sphere = SphereObstacle(start=(0.9, 0.1, 0.58), velocity=(-0.125, -0.025, -0.015),
                            radius=0.05, name="sphere")
    camera = CameraSpec(position=(1.2, 0.7, 0.9), look_at=(0.3, 0.0, 0.4),
                        resolution=(320, 240), rate_hz=15.0, noise=True)
    return record_urdf_log(config.load(profile), path, q=q, obstacles=[sphere], camera=camera,
                           duration_s=4.0, rate_hz=100.0, seed=0, compression_level=9).path


def make(name: str, out_dir: Path) -> Path:
    """Record fixture ``name`` into ``out_dir``; returns its path."""
    if name in URDF_LOGS:
        return panda_approach(out_dir / name, panda_profile(out_dir / URDF_LOGS[name]))
    if name in CLOSED_LOOP:
        from hri_tools.replay.closed_loop import record_closed_loop

        result, _ = record_closed_loop(CLOSED_LOOP[name], out_dir / name, rgb=False,
                                       labels=False, noise=False, compression_level=9)
        return result.path
    scenario, duration, seed = FIXTURES[name]
    result = record(scenario, out_dir / name, duration=duration, resolution=(320, 240),
                    seed=seed, rgb=True)
    return result.path


def messages(path: Path) -> list[tuple[str, int, bytes]]:
    """(topic, log time, payload) of every message, in file order."""
    from hri_tools.logs.reader import LogReader

    with LogReader(path) as r:
        return [(info.topic, m.log_time, bytes(m.data)) for info, m in r.messages()]


#: float64 fields may differ by this much (relative to the larger magnitude, or to 1e-3
#: below it) and the fixture still count as regenerated: the rounding of pybullet's
#: dynamics and of numpy's SIMD and BLAS kernels depends on the CPU
FLOAT_RTOL = 1e-9
#: closed-loop fixtures: the controller sees the depth frames, so a silhouette pixel
#: that flips with the rounding of a pose moves the trajectory a little
CLOSED_LOOP_DQ = 1e-5  # rad
DEPTH_PIXELS = 1e-4  # fraction of all depth pixels that may differ


@dataclass
class Comparison:
    """A regenerated fixture against the committed one."""

    same: bool  # every message identical
    structure: bool  # same topics, message counts and log times
    differing: dict[str, int] = field(default_factory=dict)  # messages per topic
    float_words: float = 0.0  # largest relative difference of a float64 field
    depth_pixels: float = 0.0  # fraction of depth pixels that differ
    max_dq: float = 0.0  # largest joint position difference (rad)
    other: str = ""  # a difference that is not a number (the first one)

    def ok(self, closed_loop: bool) -> bool:
        """Same, or the same to the rounding of the CPU (the module constants)."""
        if self.same:
            return True
        if not self.structure or self.other or self.depth_pixels > DEPTH_PIXELS:
            return False
        if closed_loop:
            return self.max_dq <= CLOSED_LOOP_DQ
        return self.float_words <= FLOAT_RTOL and self.depth_pixels == 0.0

    def summary(self) -> str:
        if self.same:
            return "same messages"
        if not self.structure:
            return "DIFFERENT (topics, message counts or log times)"
        topics = ", ".join(f"{t} ×{n}" for t, n in sorted(self.differing.items()))
        return (f"{topics} differ: float64 fields by ≤ {self.float_words:.2g} (relative), "
                f"joint positions by ≤ {self.max_dq:.2g} rad, depth pixels "
                f"{100 * self.depth_pixels:.4f}%" + (f"; {self.other}" if self.other else ""))


def _float_gap(a: bytes, b: bytes) -> float | None:
    """Largest relative difference of the 8-byte-aligned float64 words where two CDR
    payloads of one length differ (None: a difference that is not a finite float)."""
    n = (len(a) - 4) // 8 * 8
    x = np.frombuffer(a, dtype=np.float64, count=n // 8, offset=4)
    y = np.frombuffer(b, dtype=np.float64, count=n // 8, offset=4)
    if a[4 + n:] != b[4 + n:] or a[:4] != b[:4]:
        return None
    k = np.flatnonzero(x != y)
    if not np.all(np.isfinite(x[k]) & np.isfinite(y[k])):
        return None
    gap = np.abs(x[k] - y[k]) / np.maximum(np.maximum(np.abs(x[k]), np.abs(y[k])), 1e-3)
    return float(gap.max()) if k.size else 0.0


def compare(new: Path, old: Path) -> Comparison:
    """Message by message: identical, or how far the numbers are apart."""
    from hri_tools.logs import schemas as sch
    from hri_tools.logs.reader import LogReader

    a, b = messages(new), messages(old)
    if [(t, n) for t, n, _ in a] != [(t, n) for t, n, _ in b]:
        return Comparison(False, False)
    c = Comparison(a == b, True)
    if c.same:
        return c
    images = {sch.DEPTH_TOPIC, sch.RGB_TOPIC, sch.GT_LABELS_TOPIC}
    for (topic, _, x), (_, _, y) in zip(a, b, strict=True):
        if x == y:
            continue
        c.differing[topic] = c.differing.get(topic, 0) + 1
        if topic in images:
            continue
        gap = _float_gap(x, y) if len(x) == len(y) else None
        if gap is None:
            c.other = c.other or f"{topic}: a difference that is not a float64 field"
        else:
            c.float_words = max(c.float_words, gap)
    with LogReader(new) as ra, LogReader(old) as rb:
        for topic in (sch.RGB_TOPIC, sch.GT_LABELS_TOPIC):
            if c.differing.get(topic):
                c.other = c.other or f"{topic}: images differ"
        if c.differing.get(sch.DEPTH_TOPIC):
            n = total = 0
            for fa, fb in zip(ra.images(sch.DEPTH_TOPIC), rb.images(sch.DEPTH_TOPIC),
                              strict=True):
                n += int(np.count_nonzero(fa.array != fb.array))
                total += fa.array.size
            c.depth_pixels = n / max(total, 1)
        if c.differing.get(sch.JOINT_STATES_TOPIC):
            c.max_dq = float(np.abs(ra.joint_states().position
                                    - rb.joint_states().position).max())
    return c


def doc_images(fixture: Path, out_dir: Path, t: float = 3.0) -> list[Path]:
    """Depth, RGB and label PNGs of the frame nearest ``t`` s of ``fixture``."""
    import matplotlib

    matplotlib.use("Agg")
    import json

    import matplotlib.pyplot as plt

    from hri_tools.atomic import atomic_path
    from hri_tools.logs import schemas as sch
    from hri_tools.logs.reader import LogReader

    with LogReader(fixture) as r:
        def pick(topic: str) -> np.ndarray:
            best = min(r.images(topic), key=lambda f: abs(f.stamp_ns / 1e9 - t))
            return best.array.copy()

        depth, rgb, labels = pick(sch.DEPTH_TOPIC), pick(sch.RGB_TOPIC), pick(sch.GT_LABELS_TOPIC)
        names = json.loads(r.hri_metadata["labels"])
    out = []
    figs = {
        "simulation_depth.png": ("depth (mm, 0 = no reading)", depth),
        "simulation_rgb.png": ("RGB", rgb),
        "simulation_labels.png": ("ground-truth labels", labels),
    }
    for fname, (title, img) in figs.items():
        fig, ax = plt.subplots(figsize=(6.4, 5.0), dpi=100)
        if img.ndim == 3:
            ax.imshow(img)
        elif fname == "simulation_labels.png":
            shown = sorted(int(v) for v in np.unique(img))
            lut = {v: i for i, v in enumerate(shown)}
            idx = np.vectorize(lut.get)(img)
            im = ax.imshow(idx, cmap="tab20", vmin=-0.5, vmax=len(shown) - 0.5,
                           interpolation="nearest")
            cb = fig.colorbar(im, ax=ax, ticks=range(len(shown)), fraction=0.046)
            cb.ax.set_yticklabels([names.get(str(v), "background") if v else "background"
                                   for v in shown], fontsize=6)
        else:
            masked = np.ma.masked_equal(img, 0)
            cmap = plt.get_cmap("viridis").copy()
            cmap.set_bad("black")
            im = ax.imshow(masked, cmap=cmap, vmin=400, vmax=4000, interpolation="nearest")
            fig.colorbar(im, ax=ax, fraction=0.046)
        ax.set_title(f"{fixture.name}, t = {t:g} s: {title}", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
        fig.tight_layout()
        target = out_dir / fname
        with atomic_path(target, suffix=".png") as tmp:
            fig.savefig(tmp, format="png", metadata={"Software": None})
        plt.close(fig)
        out.append(target)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "fixtures", help="output directory")
    ap.add_argument("--only", choices=sorted({**FIXTURES, **CLOSED_LOOP, **URDF_LOGS}),
                    action="append",
                    help="only this fixture (repeatable)")
    ap.add_argument("--check", action="store_true",
                    help="regenerate into a temporary directory and compare with --out")
    ap.add_argument("--doc-images", action="store_true",
                    help="then write docs/img/simulation_{depth,rgb,labels}.png from a fixture")
    args = ap.parse_args(argv)
    names = args.only or [*FIXTURES, *CLOSED_LOOP, *URDF_LOGS]
    if not args.check:
        for name in names:
            path = make(name, args.out)
            print(f"{path}: {path.stat().st_size / 1e6:.2f} MB")
        if args.doc_images:
            for p in doc_images(args.out / "operator_approach.mcap", ROOT / "docs" / "img"):
                print(p)
        return 0
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            c = compare(make(name, Path(tmp)), args.out / name)
            ok = c.ok(name in CLOSED_LOOP)
            failed += not ok
            print(f"{name}: {c.summary()}" + ("" if c.same or ok else "  FAILED"))
            if name in URDF_LOGS:  # and the profile written beside it
                prof = URDF_LOGS[name]
                same = (Path(tmp) / prof).read_text() == (args.out / prof).read_text()
                failed += not same
                print(f"{prof}: " + ("same text" if same else "DIFFERENT  FAILED"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
