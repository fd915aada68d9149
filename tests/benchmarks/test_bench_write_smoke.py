"""The write benchmark runs in --smoke mode and prints both tables, every row measured."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_bench_write_smoke() -> None:
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "bench_write.py"),
                           "--smoke"], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("hri write benchmark: 10 depth 160x120, 500 joint states")
    cdr = [ln for ln in lines if ln.startswith("| cdr: ")]
    write = [ln for ln in lines if ln.startswith("| write: ")]
    assert len(cdr) == 3 * 3 + 1  # 3 encoders per stream, + the TF batch encoder
    assert len(write) == 3 * 5 + 1  # + /tf through LogWriter.write_tf, one by one
    for row in cdr + write:  # every case produced a positive time or rate and a ratio
        numbers = [float(c) for c in row.strip("|").split("|")[-2:]]
        assert all(x > 0 for x in numbers), row
