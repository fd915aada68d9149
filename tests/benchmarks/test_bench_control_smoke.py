"""The control benchmark runs in smoke mode and prints its table."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_control_smoke():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_control.py"),
                        "--smoke"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = [ln for ln in r.stdout.splitlines()
            if ln.startswith("| ") and "µs" not in ln and "---" not in ln]
    assert len(rows) == 5  # two hri sizes, the peer, two simulation rows
    for row in rows[:2]:
        us = float(row.split("|")[2])
        assert us > 0
