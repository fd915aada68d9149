"""``benchmarks/bench_record.py --smoke`` runs and prints its table."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_record_smoke():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_record.py"), "--smoke"],
                       capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "sim s / wall s" in r.stdout and "640x480" in r.stdout
