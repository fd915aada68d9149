"""The kinematics benchmark runs in smoke mode and its peers agree with hri."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_kinematics_smoke():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_kinematics.py"),
                        "--smoke"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = [ln for ln in r.stdout.splitlines()
            if ln.startswith("| ") and "µs" not in ln and "---" not in ln]
    assert len(rows) == 3
    for row in rows[1:]:
        diff = float(row.split("|")[3])
        assert diff < 1e-9, row
