"""The CLI benchmark runs in smoke mode: its tables hold measured numbers whose ratios
are the ones the columns claim, for the start-up rows, the main job and the long log."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _rows(text: str) -> dict[str, list[float]]:
    """Table rows ``| label | number | ... |`` → label: numbers (an empty cell: NaN)."""
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        nums = cells[1:]
        if len(cells) > 1 and all(re.fullmatch(r"-?\d+(\.\d+)?|", c) for c in nums) \
                and any(nums):
            rows[cells[0]] = [float(c) if c else float("nan") for c in nums]
    return rows


def test_bench_cli_smoke():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_cli.py"), "--smoke"],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    rows = _rows(r.stdout)
    peer = rows['python -c "import click" (peer)']
    for label in ("hri --version", "TAB: hri re<TAB>", "hri info fixtures/static_obstacles.mcap",
                  "hri replay ... --compare -o DIR (whole command)",
                  "hri replay LOG -o DIR (whole command)"):
        wall, _, cpu, *_ = rows[label]
        assert wall > 0 and cpu > 0, label
    for label in ("hri --version", "TAB: hri re<TAB>"):
        wall, ratio, _, _ = rows[label]
        assert abs(ratio - wall / peer[0]) <= 0.06 + 0.02 * ratio, label
    # a command includes its loops' work, so it cannot take less CPU than them; the
    # loops it reports are its own (clouds kept, kernels loaded): not faster either
    for loops, command in (("two replay loops, in-process (peer)",
                            "hri replay ... --compare -o DIR (whole command)"),
                           ("its replay loop, in-process (peer)",
                            "hri replay LOG -o DIR (whole command)")):
        lw, _, lc, _, _ = rows[loops]
        cw, ratio, cc, _, own = rows[command]
        assert cc > 0.5 * lc and own > 0.5 * lw, command
        # the times are printed to 0.01 s, the ratio from the unrounded ones
        assert abs(ratio - cw / lw) <= 0.01 + ratio * (0.006 / lw + 0.006 / cw), command
    spec = importlib.util.spec_from_file_location("bench_cli", ROOT / "benchmarks" /
                                                  "bench_cli.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert f"a {bench.SMOKE_SECONDS:g} s log (exp3, closed loop), end to end" in r.stdout
    assert "| first run after set-up |" not in r.stdout  # full mode only (minutes)
