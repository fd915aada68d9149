"""The replay benchmark runs in smoke mode and prints its tables."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_replay_smoke():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_replay.py"),
                        "--smoke"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "| hri replay, no ground truth |" in r.stdout
    stages = [ln for ln in r.stdout.splitlines() if ln.startswith("| perception |")]
    assert len(stages) == 1
