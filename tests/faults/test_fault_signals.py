"""SIGINT and SIGTERM at seeded random moments during ``hri record``, ``hri filter -o``
and ``hri replay -o`` (4 moments each by default, signals alternating, so each command
gets both twice; ``HRI_FAULT_MOMENTS=N`` for a longer soak): never a file under a final
name unless complete; a ``.partial`` always recovers with ``hri doctor --recover``.

Each moment is drawn after the output has started (its ``.partial`` or staging
folder exists) within the length of an uninterrupted run (timed in this process: the
work without a process's start-up, which comes before the output starts), so most
land while writing; the few that land after the end must leave a complete output.
Each interrupted command is a process of its own, forked from one that has already
imported the console script and the library (tests/faults/forked.py): the console
script's path, its own signals, streams and exit status, without the imports each time.
"""

from __future__ import annotations

import contextlib
import io
import os
import random
import signal
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from mcap.reader import make_reader

from tests.faults.conftest import FIXTURES, ROOT, digests
from tests.faults.forked import Forker, alive, signal_child

MOMENTS = int(os.environ.get("HRI_FAULT_MOMENTS", "4"))  # more: a longer soak
SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _messages(path: Path) -> int:
    """Messages in a complete MCAP file, read by the official library (summary needed)."""
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        assert reader.get_summary() is not None, path
        return sum(1 for _ in reader.iter_messages())


@pytest.fixture(scope="module")
def forker() -> Iterator[Forker]:
    """The parent that forks each interrupted command (tests/faults/forked.py): every
    command is a process of its own, without paying the imports each time."""
    f = Forker(ROOT)
    yield f
    f.close()


def _run_interrupted(forker: Forker, tmp: Path, argv: list[str], started: Callable[[], bool],
                     window: float, seed: int) -> tuple[int, str, int]:
    """``hri ARGV`` in a process of its own, sent a signal (alternating with ``seed``) at
    a moment drawn in ``window`` s after ``started()``: (exit status, stderr, signal)."""
    rng = random.Random(seed)
    sig = SIGNALS[seed % 2]
    err = tmp / "stderr.txt"
    pid = forker.start(argv, tmp / "stdout.txt", err)
    t0 = time.monotonic()
    while not started() and alive(pid) and time.monotonic() - t0 < 300:
        time.sleep(0.005)
    time.sleep(rng.uniform(0.0, window))
    signal_child(pid, sig)
    code = forker.wait()
    return code, err.read_text(), sig


def _timed(argv: list[str]) -> float:
    """Wall seconds of one uninterrupted ``hri ARGV`` (it must succeed), run in this
    process: how long the work lasts once a process has started, as the moments count
    it (from the output's start; a process's imports come before that)."""
    from cli.common import run
    from cli.main import hri

    out, err = io.StringIO(), io.StringIO()
    t0 = time.monotonic()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = run(hri, argv)
    assert code == 0, err.getvalue()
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
def test_record_interrupted(hri, forker, tmp_path, record_window, seed):
    out = tmp_path / "rec.mcap"
    partial = tmp_path / "rec.mcap.partial"
    code, err, sig = _run_interrupted(
        forker, tmp_path,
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
def test_filter_interrupted(hri, forker, tmp_path, short_log, filter_window, seed):
    before = digests([short_log])
    out = tmp_path / "filtered.mcap"
    partial = tmp_path / "filtered.mcap.partial"
    code, err, sig = _run_interrupted(forker, tmp_path,
                                      ["filter", str(short_log), "-o", str(out)],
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
def test_replay_interrupted(hri, forker, tmp_path, replay_window, seed):
    out = tmp_path / "D"
    partial = tmp_path / "D.partial"
    code, err, sig = _run_interrupted(
        forker, tmp_path,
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
