"""Real-writer layouts end to end: a fixture rewritten by the official mcap writer
unchunked, without statistics, without a summary, and with /joint_states and /tf split
over two channels gives the same ``hri filter --json`` and ``hri replay`` metrics as
the original (in process; kept short with --max-frames / --end)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from log_layouts import Layout, write_layout

from cli import common
from cli.main import hri
from hri_tools.logs import LogReader

FIXTURE = Path(__file__).resolve().parents[2] / "fixtures" / "static_obstacles.mcap"
SPLIT = ("/joint_states", "/tf")
LAYOUTS = [
    Layout("unchunked-split", use_chunking=False, split=SPLIT),
    Layout("no-statistics", use_statistics=False, chunk_size=256 * 1024),
    Layout("no-summary-split", summary=False, split=SPLIT, chunk_size=256 * 1024),
]
#: keys that hold timings or the log's own name, not results
VOLATILE = {"log", "ms_per_frame", "mpts_per_s", "seconds", "loop_s", "command_s",
            "timing", "output", "path"}


def _strip(x: object) -> object:
    if isinstance(x, dict):
        return {k: _strip(v) for k, v in x.items() if k not in VOLATILE}
    if isinstance(x, list):
        return [_strip(v) for v in x]
    return x


def _run(args: list[str], monkeypatch: pytest.MonkeyPatch,
         capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["hri", *args])
    code = common.run(hri)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def rewritten(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("real")
    return {lay.name: write_layout(FIXTURE, d / f"{lay.name}.mcap", lay) for lay in LAYOUTS}


def test_the_rewrites_take_the_other_paths(rewritten: dict[str, Path]) -> None:
    for name, path in rewritten.items():
        with LogReader(path) as r:
            assert not r.compiled, name  # read through the library, not the chunk scan
            if "split" in name:
                assert all(len(r.topics[t].channel_ids) == 2 for t in SPLIT)


def test_filter_json_identical(rewritten: dict[str, Path], monkeypatch: pytest.MonkeyPatch,
                               capsys: pytest.CaptureFixture[str]) -> None:
    args = ["--max-frames", "4", "--json"]
    code, out, err = _run(["filter", str(FIXTURE), *args], monkeypatch, capsys)
    assert code == 0, err
    want = _strip(json.loads(out))
    for name, path in rewritten.items():
        code, out, err = _run(["filter", str(path), *args], monkeypatch, capsys)
        assert code == 0, (name, err)
        assert _strip(json.loads(out)) == want, name


def test_replay_metrics_identical(rewritten: dict[str, Path], tmp_path: Path,
                                  monkeypatch: pytest.MonkeyPatch,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    def metrics(log: Path, out: Path) -> object:
        code, _, err = _run(["replay", str(log), "--end", "0.3", "-o", str(out), "--json",
                             "--no-figures", "--no-mcap"], monkeypatch, capsys)
        assert code == 0, (log.name, err)
        assert not err.startswith("\n")
        return _strip(json.loads((out / "metrics.json").read_text()))

    want = metrics(FIXTURE, tmp_path / "orig")
    for name, path in rewritten.items():
        assert metrics(path, tmp_path / name) == want, name
