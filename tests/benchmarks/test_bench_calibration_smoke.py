"""The calibration benchmark runs in smoke mode; robust solvers stay near the truth."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_calibration_smoke():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_calibration.py"),
                        "--smoke"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = {ln.split("|")[1].strip(): ln for ln in r.stdout.splitlines()
            if ln.startswith("| ") and "solver" not in ln and "---" not in ln}
    assert len(rows) == 5
    errs = {name: [float(x) for x in re.findall(r"\(\s*([\d.]+)\)", row.split("|", 2)[2])]
            for name, row in rows.items()}
    assert all(len(e) == 2 for e in errs.values())
    assert max(errs["hri robust (LM + rejection)"]) < 20.0
    # the two closed forms are the same estimate
    assert errs["hri closed-form (SVD)"] == errs["scipy align_vectors"]
