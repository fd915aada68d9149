"""Shared fixtures."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import numpy as np
import pytest

from hri_tools import kernel_cache
from hri_tools.robot import RobotModel, load_robot

_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:  # for the helper modules beside this file (mcap_copy)
    sys.path.insert(0, _HERE)

_SESSION_SIGNALS = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}


# numba's cache, shared by the test workers and the commands they start, saves and loads
# under a lock (hri_tools.kernel_cache; importing hri_tools installs it when numba loads)
kernel_cache.install()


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
