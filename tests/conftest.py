"""Shared fixtures."""

from __future__ import annotations

import os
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


#: The slowest files (s; the sums of their slowest tests in a whole run on two workers,
#: ``--durations=60``, 2026-12-17 20:55): a worker runs them first (:func:`_slow_first`).
SLOW_FILES = {
    "tests/faults/test_fault_signals.py": 30.6,
    "tests/replay/test_replay_run.py": 29.2,
    "tests/replay/test_replay_figures.py": 24.8,
    "tests/calibration/test_calib_log_cli.py": 24.6,
    "tests/cli/test_warmup.py": 18.1,
    "tests/replay/test_replay_experiments.py": 17.5,
    "tests/benchmarks/test_bench_cli_smoke.py": 15.5,
    "tests/robot/test_robot_shape_filter.py": 11.4,
    "tests/sensing/test_sensing_realsense_log.py": 11.2,
    "tests/view/test_view_replay.py": 10.5,
    "tests/filtering/test_filtering_logrun.py": 9.4,
    "tests/faults/test_fault_workers.py": 9.3,
    "tests/sim/test_sim_fixtures.py": 6.5,
    "tests/view/test_view_playback.py": 5.8,
    "tests/view/test_view_log.py": 5.4,
    "tests/replay/test_replay_output_foxglove.py": 5.4,
    "tests/robot/test_robot_shape_fit.py": 5.2,
    "tests/replay/test_replay_metrics_schema.py": 4.7,
    "tests/benchmarks/test_bench_filter_smoke.py": 4.7,
}


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    _slow_first(items)


def _slow_first(items: list[pytest.Item]) -> None:
    """Under pytest-xdist (``--no-loadscope-reorder`` in pyproject's addopts: xdist
    otherwise reorders the files by their number of tests, which puts the heaviest
    one-test files last), the files of :data:`SLOW_FILES` first, slowest first (the
    longest-first rule: the two workers then end within a small file of each other);
    the other files, and the tests in each file, in their order. Every worker sorts
    the same collection the same way, as xdist requires. Serial runs keep the order."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        items.sort(key=lambda item: -SLOW_FILES.get(item.nodeid.split("::")[0], 0.0))


@pytest.hookimpl(wrapper=True)
def pytest_collection(session: pytest.Session):
    """Collect with bytecode writing on: pytest then caches each test module's rewritten
    asserts (``tests/**/__pycache__``, hash-checked, written atomically) instead of
    rewriting all of them in every worker of every run when ``PYTHONDONTWRITEBYTECODE``
    is set (as in this sandbox): about 4 s of CPU per worker (docs/testing.md)."""
    saved, sys.dont_write_bytecode = sys.dont_write_bytecode, False
    try:
        return (yield)
    finally:
        sys.dont_write_bytecode = saved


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
