"""Reproduce docs/experiments.md: Experiments 1-3 replayed with and without avoidance.

    .venv/bin/python scripts/make_experiments.py             # the closed-loop fixtures
    .venv/bin/python scripts/make_experiments.py --noise     # also record them with noise

Writes docs/img/experiments/<exp>_<figure>.png (the figures of :data:`FIGURES`, as
``hri replay LOG --compare`` draws them) and prints the
markdown tables of docs/experiments.md: the numbers, and per experiment whether the
run shows what the dissertation says: the ``claims`` that ``hri replay --compare
avoidance`` writes into metrics.json (:func:`hri_tools.replay.claims.experiment_claims`).
``--noise`` first records exp1-exp3 in closed loop with the Kinect's noise model
(as ``hri record --scenario expN --controller`` does) into a temporary folder, and
prints their tables too.
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from hri_tools.config import Config  # noqa: E402
from hri_tools.replay.report import ReplayJob, run_job  # noqa: E402
from hri_tools.replay.run import ReplayOptions  # noqa: E402

#: The figures each experiment's page shows (docs/replay.md, docs/experiments.md).
FIGURES = {"exp1": ("ee_position", "errors", "distances", "cartesian_control",
                    "joint_control", "snapshot"),
           "exp2": ("distances", "errors", "ee_position"),
           "exp3": ("distances", "errors", "ee_position", "joint_control", "snapshot")}


def _mm(v: float | None) -> str:
    return "-" if v is None else f"{v * 1e3:.1f}"


def table(logs: dict[str, Path], img: Path | None) -> str:
    rows = ["| experiment | run | true min distance (mm) | min EE-obstacle, cloud (mm) | "
            "final error (mm) | regulating (s) | switches | local minima | task done |",
            "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    checks = ["| experiment | the dissertation says / the test needs | this run shows it | how |",
              "| --- | --- | --- | --- |"]
    for name, log in logs.items():
        with tempfile.TemporaryDirectory() as tmp:
            s = run_job(ReplayJob(str(log), tmp, Config(), ReplayOptions(), "avoidance",
                                  figures=img is not None, mcap=False))
            full = json.loads((Path(tmp) / "metrics.json").read_text())
            for c in full.get("claims", []):
                checks.append(f"| {name} | {c['claim']} | {'**yes**' if c['shown'] else '**no**'} "
                              f"| {c['detail']} |")
            if img is not None:
                img.mkdir(parents=True, exist_ok=True)
                for fig in FIGURES[name]:
                    shutil.copy(Path(tmp) / f"{fig}.png", img / f"{name}_{fig}.png")
        for run, h in s["runs"].items():
            rows.append(f"| {name} | {run.replace('_', ' ')} | "
                        f"{_mm(h['true_min_robot_obstacle_distance_m'])} | "
                        f"{_mm(h['min_ee_obstacle_distance_m'])} | "
                        f"{_mm(h['position_error_final_m'])} | {h['regulating_s']:.1f} | "
                        f"{h['switch_count']} | {h['local_minimum_count']} | "
                        f"{'yes' if h['task_completed'] else 'no'} |")
    return "\n".join(rows) + "\n\n" + "\n".join(checks)


def main() -> int:
    logs = {f"exp{k}": ROOT / "fixtures" / f"exp{k}_closed_loop.mcap" for k in (1, 2, 3)}
    print("Closed-loop fixtures (exact depth):\n")
    print(table(logs, ROOT / "docs" / "img" / "experiments"))
    if "--noise" in sys.argv:
        from hri_tools.replay.closed_loop import record_closed_loop

        with tempfile.TemporaryDirectory() as tmp:
            noisy = {}
            for name in logs:
                out = Path(tmp) / f"{name}.mcap"
                record_closed_loop(name, out, rgb=False)
                noisy[name] = out
            print("\nRecorded with the Kinect noise model (seed 0):\n")
            print(table(noisy, None))
    return 0


if __name__ == "__main__":
    sys.exit(main())
