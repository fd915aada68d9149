"""The warm-up (``python -m cli.warmup``, run by scripts/setup.sh) compiles every
kernel signature the README's main job asks for.

Independent of the cache: each process lists the signatures its numba dispatchers
hold (compiled or loaded from the cache, :func:`cli.compiling.kernel_signatures`), so
a warm tree checks the same thing as a cold one."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _probe(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "cli.compiling", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _result(p: subprocess.Popen[str]) -> dict:
    out, err = p.communicate(timeout=900)
    assert p.returncode == 0, err
    got = json.loads(out.strip().splitlines()[-1])
    assert got["code"] == 0, err
    return got


#: The main job is probed on exp1 up to this time (s from its first joint state):
#: obstacles are in view from 2.5 s (hri_tools.warmup.OBSTACLE_WINDOW). Checked once
#: (2026-12-17): ``--end 3.0`` asks for the same 17 kernel signatures as the whole
#: log (a cached probe 6 s instead of 25 s); ``--end 2.0`` (no obstacle yet) misses
#: 3 of them (robot_points, _sorted_rows, neighbour_counts).
MAIN_JOB_END = "3.0"


def test_the_main_job_uses_only_signatures_the_warm_up_compiles(tmp_path):
    """The warm-up's replay step (run whole, as scripts/setup.sh runs it) holds every
    kernel signature the README's main job (``hri replay exp1 --compare``, figures and
    replay.mcap included) asks for. The main job runs on the first
    :data:`MAIN_JOB_END` s of exp1, which reach the same signatures as the whole log
    (the obstacle kernels too: asserted below)."""
    # one after the other: with a stale cache both would compile, and two processes
    # adding signatures to one kernel's cache index at once can corrupt it
    # (docs/testing.md); the other test worker keeps the second core busy meanwhile
    warmed = {tuple(k) for k in _result(_probe("warmup", "--step", "replay"))["kernels"]}
    job = _probe("replay", "fixtures/exp1_closed_loop.mcap", "--compare",
                 "--end", MAIN_JOB_END, "-o", str(tmp_path / "o"))
    used = {tuple(k) for k in _result(job)["kernels"]}
    assert (tmp_path / "o" / "replay.mcap").is_file()
    assert any(q == "neighbour_counts" or q.endswith(".neighbour_counts")
               for _, q, _ in used), "the main job saw no obstacle (fixture changed?)"
    missing = sorted(used - warmed)
    assert not missing, f"the warm-up misses (add them to hri_tools.warmup): {missing}"
