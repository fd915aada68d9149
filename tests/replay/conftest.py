"""Closed-loop logs recorded once per test session (short, small)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hri_tools.replay.closed_loop import record_closed_loop


@pytest.fixture(scope="session")
def closed_loop_log(tmp_path_factory) -> Path:
    """1.5 s of exp1 in closed loop, with sensor noise, no RGB."""
    out = tmp_path_factory.mktemp("cl") / "exp1_short.mcap"
    record_closed_loop("exp1", out, duration=1.5, rgb=False)
    return out


@pytest.fixture(scope="session")
def circle_log(tmp_path_factory) -> Path:
    """2 s of exp3 (circle tracking) in closed loop, the operator approaching."""
    out = tmp_path_factory.mktemp("cl") / "exp3_short.mcap"
    record_closed_loop("exp3", out, duration=2.0, rgb=False, labels=False)
    return out
