"""Reproduce docs/simulations.md: Table 3.1's rows (and the singular stop), each
simulated with and without avoidance, and whether each run shows the
dissertation's claim.

    .venv/bin/python scripts/make_simulations.py            # tables on stdout
    .venv/bin/python scripts/make_simulations.py --figures  # also docs/img/control/simulations

Each row is ``hri simulate --scenario NAME --compare`` (the same library call);
the claims are :func:`hri_tools.replay.claims.run_claims`, given the other
rows' runs for the claims that compare two rows (II against I, IV and V against
III, VI against IV).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from hri_tools.replay.claims import run_claims  # noqa: E402
from hri_tools.replay.sim_report import simulate  # noqa: E402

SCENARIOS = ("sim1", "sim2", "sim3", "sim4", "sim5", "sim6", "singular")
FIGURES = {"sim1": ("min_distance",), "sim2": ("min_distance", "errors"),
           "sim3": ("min_distance",), "sim4": ("min_distance", "errors", "trajectory"),
           "sim5": ("min_distance", "trajectory"), "sim6": ("min_distance", "errors"),
           "singular": ("errors",)}


def _f(v: float | None, fmt: str = ".3f") -> str:
    return "—" if v is None else format(v, fmt)


def results_table(out: dict[str, dict[str, Any]]) -> str:
    rows = ["| sim | run | task completed | waypoint times (s) | ‖e_p‖ max (m) | "
            "min η links (m) (segment, t) | min EE–obstacle (m) | min surface, ground truth (m) "
            "| switches | stopped |",
            "| --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | --- |"]
    for name, res in out.items():
        for run in ("no_avoidance", "avoidance"):
            m = res["runs"][run]
            wp = m.get("waypoints")
            times = ", ".join(f"{x:.2f}" for x in wp["times_s"]) if wp and wp["times_s"] \
                else "—"
            near = (f"{m['min_link_eta_m']:.3f} "
                    f"({m['min_link_eta_segment'].replace('arm_left_', '')}, "
                    f"{m['min_link_eta_t_s']:.2f} s)") if m["min_link_eta_m"] is not None else "—"
            stop = "w < threshold" if m["stopped"] else "—"
            rows.append(f"| {name} | {'with' if run == 'avoidance' else 'without'} | "
                        f"{'yes' if m['task_completed'] else 'no'} | {times} | "
                        f"{m['position_error_max_m']:.4f} | {near} | "
                        f"{_f(m['min_ee_obstacle_distance_m'])} | "
                        f"{_f(m['true_min_chain_obstacle_distance_m'])} | {m['switch_count']} | "
                        f"{stop} |")
    return "\n".join(rows)


def claims_table(out: dict[str, dict[str, Any]]) -> str:
    runs = {name: res["runs"] for name, res in out.items()}
    rows = ["| sim | the dissertation says / the test needs | this run shows it | how |",
            "| --- | --- | --- | --- |"]
    for name, r in runs.items():
        for c in run_claims(name, r, runs):
            rows.append(f"| {name} | {c['claim']} | {'**yes**' if c['shown'] else '**no**'} | "
                        f"{c['detail']} |")
    return "\n".join(rows)


def main() -> int:
    figures = "--figures" in sys.argv
    img = ROOT / "docs" / "img" / "control" / "simulations"
    out: dict[str, dict[str, Any]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in SCENARIOS:
            d = Path(tmp) / name
            out[name] = simulate(name, d, mode="compare", figures=figures)
            if figures:
                img.mkdir(parents=True, exist_ok=True)
                for fig in FIGURES[name]:
                    shutil.copy(d / f"{fig}.png", img / f"{name}_{fig}.png")
    print(results_table(out))
    print()
    print(claims_table(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
