"""The warm-up (``python -m cli.warmup``, run by scripts/setup.sh) compiles every
kernel signature the README's main job asks for.

Independent of the cache: a process lists the signatures its numba dispatchers hold
(compiled or loaded from the cache, :func:`cli.compiling.kernel_signatures`), so a
warm tree checks the same thing as a cold one."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: The main job is probed on exp1 up to this time (s from its first joint state):
#: obstacles are in view from 2.5 s (hri_tools.warmup.OBSTACLE_WINDOW). Checked once
#: (2026-12-17): ``--end 3.0`` asks for the same 17 kernel signatures as the whole
#: log (a cached probe 6 s instead of 25 s); ``--end 2.0`` (no obstacle yet) misses
#: 3 of them (robot_points, _sorted_rows, neighbour_counts).
MAIN_JOB_END = "3.0"

#: One fresh process: the warm-up's replay step, then the main job, each through
#: :func:`cli.compiling.probe` (what ``python -m cli.compiling ARGS`` runs); the last
#: line of stdout is both probes' JSON.
PROBES = """
import json, sys
from cli.compiling import probe
warm = probe(["warmup", "--step", "replay"])
job = probe(sys.argv[1:])
print(json.dumps({"warm": warm, "job": job}))
"""


def test_the_main_job_uses_only_signatures_the_warm_up_compiles(tmp_path):
    """The warm-up's replay step (run whole, as scripts/setup.sh runs it) holds every
    kernel signature the README's main job (``hri replay exp1 --compare``, figures and
    replay.mcap included) asks for. The main job runs on the first
    :data:`MAIN_JOB_END` s of exp1, which reach the same signatures as the whole log.

    Both run in one fresh process, the job after the warm-up (one start-up and one
    load of the kernels instead of two): a dispatcher only gains signatures, and
    numba, able to compile, runs a call only on an exact match (otherwise it compiles
    one), so the signatures the job adds are exactly those it asks for and the
    warm-up lacks, and the job compiles nothing iff there are none. The job saw the
    obstacles (their kernels ran) by the warm-up's own criterion: each run reports a
    link clearance and a ground-truth distance (``hri_tools.warmup._check_obstacles``)."""
    out = tmp_path / "o"
    p = subprocess.run([sys.executable, "-c", PROBES, "replay",
                        "fixtures/exp1_closed_loop.mcap", "--compare", "--end", MAIN_JOB_END,
                        "-o", str(out)],
                       cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout.strip().splitlines()[-1])
    warm, job = got["warm"], got["job"]
    assert warm["code"] == 0 and job["code"] == 0, p.stderr
    warmed = {tuple(k) for k in warm["kernels"]}
    held = {tuple(k) for k in job["kernels"]}  # the warm-up's and the job's
    assert warmed  # the warm-up's kernels ran (a dispatcher only gains signatures)
    assert (out / "replay.mcap").is_file()
    assert any(name.endswith(".png") for name in (p.name for p in out.iterdir()))
    runs = json.loads((out / "metrics.json").read_text())["runs"]
    assert len(runs) == 2, sorted(runs)  # --compare: with and without avoidance
    for name, run in runs.items():
        assert run["min_link_clearance_m"] is not None, \
            f"the main job's {name} run saw no obstacle (fixture changed?)"
        assert run["true_min_robot_obstacle_distance_m"] is not None, name
    missing = sorted(held - warmed)
    assert not missing, f"the warm-up misses (add them to hri_tools.warmup): {missing}"
    assert job["compiled"] == [], job["compiled"]
