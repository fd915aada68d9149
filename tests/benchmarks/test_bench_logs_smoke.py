"""The log benchmark runs in --smoke mode and prints its table."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_bench_logs_smoke() -> None:
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "bench_logs.py"), "--smoke"],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("hri log benchmark: 30 depth frames 160x120")
    rows = [ln for ln in lines if ln.startswith(("write:", "read frames:", "read joints:"))]
    assert len(rows) == 11
    assert sum("(peer)" in ln for ln in rows) == 2  # each read work has its library peer
    for row in rows:  # every case produced positive throughputs
        numbers = [float(x) for x in row.split()[-4:-1] if x.replace(".", "").isdigit()]
        assert numbers and all(n > 0 for n in numbers), row
