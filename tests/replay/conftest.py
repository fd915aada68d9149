"""Closed-loop logs recorded once per test run (short, small)."""

from __future__ import annotations

import fcntl
import os
from collections.abc import Callable
from pathlib import Path

import pytest

from hri_tools.replay.closed_loop import record_closed_loop


def _recorded_once(tmp_path_factory: pytest.TempPathFactory, name: str,
                   record: Callable[[Path], None]) -> Path:
    """``record(path)``'s log, made once per run. Under pytest-xdist the workers share
    it through this run's temporary folder (``closed_loop_logs/``): the first worker to
    need it records it under a lock (into a temporary name, then renamed), the others
    read that file. The recording is seeded, so a worker that recorded it itself would
    get the same bytes. Tests only read it (those that edit a log copy it first)."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        out = tmp_path_factory.mktemp("cl") / name
        record(out)
        return out
    shared = tmp_path_factory.getbasetemp().parent / "closed_loop_logs"
    shared.mkdir(exist_ok=True)
    out = shared / name
    with open(shared / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not out.exists():
            tmp = shared / f"tmp-{os.getpid()}-{name}"
            record(tmp)
            os.replace(tmp, out)
    return out


@pytest.fixture(scope="session")
def closed_loop_log(tmp_path_factory) -> Path:
    """1.5 s of exp1 in closed loop, with sensor noise, no RGB."""
    return _recorded_once(tmp_path_factory, "exp1_short.mcap", lambda out: record_closed_loop(
        "exp1", out, duration=1.5, rgb=False))


@pytest.fixture(scope="session")
def circle_log(tmp_path_factory) -> Path:
    """2 s of exp3 (circle tracking) in closed loop, the operator approaching."""
    return _recorded_once(tmp_path_factory, "exp3_short.mcap", lambda out: record_closed_loop(
        "exp3", out, duration=2.0, rgb=False, labels=False))
