"""Make the calibration test helpers (calib_synthetic.py) importable; a fixture that
reads each calibration log once per module."""

from __future__ import annotations

import copy
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)


@pytest.fixture(scope="module")
def each_log_read_once() -> Iterator[None]:
    """For a module whose tests run ``hri calibrate`` on the same log with the same
    reading options more than once (``pytestmark = pytest.mark.usefixtures(...)``):
    the library's reading of a log into observations (``observations_from_log``, 3 s
    of CPU on the fixture's 271 frames) runs once per log file and options in the
    module, and each later call gets a deep copy of that result (and no progress
    bar). Every command still runs whole on its observations: solvers, comparison,
    outputs, notes and errors (a read that fails is not kept)."""
    from hri_tools.calibration import log_source

    read = log_source.observations_from_log
    kept: dict[tuple[str, int, str, str], Any] = {}

    def once(path: Any, robot: Any, options: Any = None, progress: Any = None) -> Any:
        p = Path(path)
        key = (str(p.resolve()), p.stat().st_mtime_ns if p.exists() else 0, repr(options),
               repr(robot.links))
        if key not in kept:
            kept[key] = read(path, robot, options, progress)
        return copy.deepcopy(kept[key])

    mp = pytest.MonkeyPatch()
    mp.setattr(log_source, "observations_from_log", once)
    yield
    mp.undo()
