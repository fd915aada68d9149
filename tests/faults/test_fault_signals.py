"""SIGINT and SIGTERM at seeded random moments during ``hri record``, ``hri filter -o``
and ``hri replay -o`` (4 moments each by default, signals alternating, so each command
gets both twice; ``HRI_FAULT_MOMENTS=N`` for a longer soak): never a file under a final
name unless complete; a ``.partial`` always recovers with ``hri doctor --recover``.

Each moment is drawn after the output has started (its ``.partial`` or staging
folder exists) within the length of an uninterrupted run, so most land while
writing; the few that land after the end must leave a complete output.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from mcap.reader import make_reader

from tests.faults.conftest import FIXTURES, ROOT, RUNNER, digests

MOMENTS = int(os.environ.get("HRI_FAULT_MOMENTS", "4"))  # more: a longer soak
SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _messages(path: Path) -> int:
    """Messages in a complete MCAP file, read by the official library (summary needed)."""
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        assert reader.get_summary() is not None, path
        return sum(1 for _ in reader.iter_messages())


def _run_interrupted(argv: list[str], started: Callable[[], bool], window: float, seed: int
                     ) -> tuple[int, str, int]:
    rng = random.Random(seed)
    sig = SIGNALS[seed % 2]
    p = subprocess.Popen([sys.executable, "-c", RUNNER, *argv], cwd=ROOT, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    t0 = time.monotonic()
    while not started() and p.poll() is None and time.monotonic() - t0 < 300:
        time.sleep(0.005)
    time.sleep(rng.uniform(0.0, window))
    if p.poll() is None:
        p.send_signal(sig)
    _, err = p.communicate(timeout=300)
    return p.returncode, err, sig


def _timed(argv: list[str]) -> float:
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-c", RUNNER, *argv], cwd=ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return time.monotonic() - t0


def _check_partial(hri, partial: Path, err: str, tmp: Path) -> None:
    assert str(partial) in err and "hri doctor" in err and "--recover" in err, err
    rec = tmp / f"recovered-{partial.name}.mcap"
    r = hri("doctor", partial, "--recover", rec)
    assert r.code in (0, 1) and "Traceback" not in r.err, r.err
    assert rec.exists(), r.err
    _messages(rec)


def _check_outcome(code: int, err: str, sig: int, final: Path) -> int:
    """Check one interrupted run; returns 0 when the signal came after the output was
    complete (exit 0; killed by it while the interpreter shut down; or exit 130 after
    the final rename, saying no partial was kept): the caller checks the output whole."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert "Traceback" not in err, err
    if code == 0 or (code == -sig and not lines and final.exists()):
        return 0
    assert code == 130, (code, sig, err)
    assert len(lines) == 1 and lines[0].startswith("hri: interrupted"), err
    if final.exists():
        # the signal came after the output's final rename, before the command returned:
        # the output is whole (the caller checks it) and no partial was kept
        assert "no partial output kept" in lines[0], err
        return 0
    return code


@pytest.fixture(scope="module")
def _recorded(tmp_path_factory) -> tuple[Path, float]:
    """One uninterrupted 1 s recording (sim1, no RGB), timed: (log, wall s)."""
    out = tmp_path_factory.mktemp("src") / "sim1.mcap"
    seconds = _timed(["record", "--scenario", "sim1", "-o", str(out), "--duration", "1",
                      "--no-rgb"])
    return out, seconds


@pytest.fixture(scope="module")
def short_log(_recorded) -> Path:
    """A 1 s recording (sim1, no RGB): the input of the filter and replay moments."""
    return _recorded[0]


@pytest.fixture(scope="module")
def record_window(_recorded) -> float:
    """Wall seconds of the uninterrupted recording the record moments interrupt."""
    return _recorded[1]


@pytest.mark.parametrize("seed", range(MOMENTS))
def test_record_interrupted(hri, tmp_path, record_window, seed):
    out = tmp_path / "rec.mcap"
    partial = tmp_path / "rec.mcap.partial"
    code, err, sig = _run_interrupted(
        ["record", "--scenario", "sim1", "-o", str(out), "--duration", "1", "--no-rgb"],
        partial.exists, record_window / 2, seed)
    code = _check_outcome(code, err, sig, out)
    if code == 0:
        assert _messages(out) > 0 and not partial.exists()
    elif partial.exists():
        _check_partial(hri, partial, err, tmp_path)


@pytest.fixture(scope="module")
def filter_window(short_log, tmp_path_factory) -> float:
    out = tmp_path_factory.mktemp("w") / "f.mcap"
    return _timed(["filter", str(short_log), "-o", str(out)])


@pytest.mark.parametrize("seed", range(MOMENTS))
def test_filter_interrupted(hri, tmp_path, short_log, filter_window, seed):
    before = digests([short_log])
    out = tmp_path / "filtered.mcap"
    partial = tmp_path / "filtered.mcap.partial"
    code, err, sig = _run_interrupted(["filter", str(short_log), "-o", str(out)],
                                      partial.exists, filter_window / 2, 100 + seed)
    code = _check_outcome(code, err, sig, out)
    assert digests([short_log]) == before
    if code == 0:
        assert _messages(out) > 0 and not partial.exists()
    elif partial.exists():
        _check_partial(hri, partial, err, tmp_path)


@pytest.fixture(scope="module")
def replay_window(tmp_path_factory) -> float:
    out = tmp_path_factory.mktemp("w") / "rp"
    return _timed(["replay", str(FIXTURES / "exp1_closed_loop.mcap"), "--end", "0.5",
                   "--no-figures", "-o", str(out)])


@pytest.mark.parametrize("seed", range(MOMENTS))
def test_replay_interrupted(hri, tmp_path, replay_window, seed):
    out = tmp_path / "D"
    partial = tmp_path / "D.partial"
    code, err, sig = _run_interrupted(
        ["replay", str(FIXTURES / "exp1_closed_loop.mcap"), "--end", "0.5", "--no-figures",
         "-o", str(out)],
        lambda: any(tmp_path.glob(".D.tmp-*")), replay_window * 0.8, 200 + seed)
    code = _check_outcome(code, err, sig, out)
    if code == 0:
        assert _messages(out / "replay.mcap") > 0 and not partial.exists()
        return
    assert not list(tmp_path.glob(".D.*")), "a staging folder was left behind"
    if partial.exists():
        assert str(partial) in err, err
        logs = list(partial.glob("replay.mcap*"))
        assert all(p.name == "replay.mcap.partial" for p in logs), logs
        for p in logs:
            _check_partial(hri, p, err, tmp_path)
