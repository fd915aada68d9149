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


def test_the_main_job_uses_only_signatures_the_warm_up_compiles(tmp_path):
    # both at once (2 cores); numba writes each cache file atomically
    warm = _probe("warmup", "--step", "replay")
    job = _probe("replay", "fixtures/exp1_closed_loop.mcap", "--compare", "-o",
                 str(tmp_path / "o"))
    warmed = {tuple(k) for k in _result(warm)["kernels"]}
    used = {tuple(k) for k in _result(job)["kernels"]}
    assert (tmp_path / "o" / "replay.mcap").is_file()
    assert any(q == "neighbour_counts" or q.endswith(".neighbour_counts")
               for _, q, _ in used), "the main job saw no obstacle (fixture changed?)"
    missing = sorted(used - warmed)
    assert not missing, f"the warm-up misses (add them to hri_tools.warmup): {missing}"
