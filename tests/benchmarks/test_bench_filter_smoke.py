"""The filtering benchmark runs in --smoke mode and prints its table."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_filter_smoke() -> None:
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_filter.py"), "--smoke",
                          "--json"], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    methods = {r["method"] for r in rows}
    assert {"spheres", "cylinders", "ellipsoids"} <= methods
    assert any(m.startswith("peer") for m in methods)
    for r in rows:
        assert r["removal_ms"] > 0
        if not r["method"].startswith("peer"):
            assert r["brute_ms"] > 0 and r["pipeline_ms"] > 0
            assert 0.5 < r["recall"] <= 1.0
