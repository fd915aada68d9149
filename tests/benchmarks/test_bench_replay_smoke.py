"""The replay benchmark runs in smoke mode and prints its tables."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_replay_smoke(capsys, monkeypatch):
    """In-process (the script's command line is not what is tested), on the smoke's
    0.5 s log: the peer row, each of the three cases (compiled ground truth, none,
    pybullet's) with its wall time, speeds and ratio, and the stage table once, a row
    per stage (the ground truth's timed, > 0, in both ground-truth cases)."""
    spec = importlib.util.spec_from_file_location("bench_replay",
                                                  ROOT / "benchmarks" / "bench_replay.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    monkeypatch.setattr("sys.argv", ["bench_replay.py", "--smoke"])
    bench.main()
    out = capsys.readouterr().out
    assert "| peer: bare mcap iteration over the log |" in out
    number = r" [0-9]+\.[0-9]+ "
    for label, _, _ in bench.CASES:  # wall, × real time, × median, ratio (median ratio)
        assert re.search(rf"\| {re.escape(label)} \|(?:{number}\|){{3}} [0-9.]+× \(", out), label
    assert "| hri replay, no ground truth |" in out
    for stage in ("perception", "control", "ground_truth"):
        rows = [ln for ln in out.splitlines() if ln.startswith(f"| {stage} |")]
        assert len(rows) == 1, (stage, out)
    (truth,) = [ln for ln in out.splitlines() if ln.startswith("| ground_truth |")]
    assert re.fullmatch(r"\| ground_truth \|" + r"(?:" + number + r"\|){4}", truth), truth
    assert all(float(v) > 0 for v in truth.split("|")[4:6]), truth
