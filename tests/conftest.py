"""Shared fixtures."""

from __future__ import annotations

import signal

import numpy as np
import pytest

from hri_tools.robot import RobotModel, load_robot

_SESSION_SIGNALS = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}


@pytest.fixture(autouse=True)
def _signal_handlers_restored():
    """Each test starts and ends with SIGINT and SIGTERM as the session began:
    ``cli.common.run(hri)`` without args takes the console-script path, which ignores
    both once the command has ended; in-process (a test or a module fixture), that would
    leave the rest of the session deaf to Ctrl-C."""
    for sig, handler in _SESSION_SIGNALS.items():
        signal.signal(sig, handler)
    yield
    for sig, handler in _SESSION_SIGNALS.items():
        signal.signal(sig, handler)


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    """The bundled DIA10 stand-in."""
    return load_robot()


@pytest.fixture()
def rng() -> np.random.Generator:
    """A seeded generator (each test gets the same stream)."""
    return np.random.default_rng(20141)


@pytest.fixture()
def hri_cli(capsys, monkeypatch):
    """Run ``hri ARGS`` in-process through the real error mapping: (exit code, out, err).

    For tests of what a command computes; each command keeps one real subprocess test
    (tests/cli/test_cli_main.py) for the console script itself."""
    from cli import common
    from cli.main import hri

    def run(*args: str) -> tuple[int, str, str]:
        capsys.readouterr()
        monkeypatch.setattr("sys.argv", ["hri", *map(str, args)])
        # explicit args: the in-process path, which restores the signal handlers
        code = common.run(hri, list(map(str, args)))
        out = capsys.readouterr()
        return code, out.out, out.err

    return run
