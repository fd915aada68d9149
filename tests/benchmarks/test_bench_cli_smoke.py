"""The CLI benchmark runs in smoke mode: its tables hold measured numbers whose ratios
are the ones the columns claim."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _rows(text: str) -> dict[str, list[float]]:
    """Table rows ``| label | number | ... |`` → label: numbers."""
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) > 1 and all(re.fullmatch(r"-?\d+(\.\d+)?", c) for c in cells[1:]):
            rows[cells[0]] = [float(c) for c in cells[1:]]
    return rows


def test_bench_cli_smoke():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_cli.py"), "--smoke"],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    rows = _rows(r.stdout)
    peer = rows['python -c "import click" (peer)']
    for label in ("hri --version", "TAB: hri re<TAB>", "hri info fixtures/static_obstacles.mcap",
                  "hri replay ... --compare -o DIR (whole command)"):
        wall, _, cpu, _ = rows[label]
        assert wall > 0 and cpu > 0, label
    for label in ("hri --version", "TAB: hri re<TAB>"):
        wall, ratio, _, _ = rows[label]
        assert abs(ratio - wall / peer[0]) <= 0.06 + 0.02 * ratio, label
    # the whole command includes its loops' work, so it cannot take less CPU than them
    loops = rows["two replay loops, in-process (peer)"]
    command = rows["hri replay ... --compare -o DIR (whole command)"]
    assert command[2] > 0.5 * loops[2]
    assert "| first run after set-up |" not in r.stdout  # full mode only (minutes)
