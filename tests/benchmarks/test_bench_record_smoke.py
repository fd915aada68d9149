"""``benchmarks/bench_record.py --smoke`` runs every row and prints its table."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_record_smoke(capsys):
    """In-process (the script's command line is not what is tested; its ``main(argv)``
    is): each of the four rows (320x240 and 640x480, with and without RGB) records
    (frames written) and renders once, with a positive number in every column."""
    spec = importlib.util.spec_from_file_location("bench_record",
                                                  ROOT / "benchmarks" / "bench_record.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--smoke"]) == 0
    out = capsys.readouterr().out
    assert "sim s / wall s" in out
    number = r"\s*([0-9]+\.[0-9]+)\s*"
    for res in ("320x240", "640x480"):
        for rgb in ("yes", "no"):
            row = re.search(rf"│\s*{res}\s*│\s*{rgb}\s*│" + "│".join([number] * 5) + "│", out)
            assert row, (res, rgb, out)
            assert all(float(v) > 0 for v in row.groups()), row.group(0)
