"""The compiled control cycles reproduce the Python cycles bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hri_tools.replay import cycles
from hri_tools.replay.run import ReplayOptions, replay_log

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


def _same_runs(a, b) -> None:
    np.testing.assert_array_equal(a.q, b.q)
    assert a.records.keys() == b.records.keys()
    for name, col in a.records.items():
        if col.dtype == object:
            assert list(col) == list(b.records[name]), name
        else:
            np.testing.assert_array_equal(col, b.records[name], err_msg=name)
    assert a.switches == b.switches
    assert a.waypoints == b.waypoints
    assert a.stop == b.stop
    np.testing.assert_array_equal(a.truth_min_robot, b.truth_min_robot)


@pytest.mark.parametrize(("log", "options", "event"), [
    ("exp3_closed_loop.mcap", {"end": 6.0}, "switches"),  # circle, the §3.4 switch
    ("exp3_closed_loop.mcap", {"end": 3.0, "avoidance": False}, "switches"),
    ("exp2_closed_loop.mcap", {"end": 4.0}, "waypoints"),  # two waypoints reached by 4 s
    ("exp1_closed_loop.mcap", {"end": 4.0}, ""),  # regulation
    ("exp1_closed_loop.mcap", {"end": 4.0, "task": "circle"}, "switches"),
])
def test_compiled_cycles_equal_the_python_cycles(log, options, event, monkeypatch) -> None:
    """Bit for bit, on a window of each log that holds its event: the §3.4 switches
    (exp3, exp1 with a circle), the waypoint advances (exp2: the first two, by 4 s) and
    plain regulation (exp1); the Python cycles cost 0.2 ms each."""
    opt = ReplayOptions(**options)
    python = replay_log(FIXTURES / log, options=opt, compiled=False)
    ran = []
    run = cycles.CompiledCycles.run

    def counting(self, n):
        block = run(self, n)
        ran.append(len(block))
        return block

    monkeypatch.setattr(cycles.CompiledCycles, "run", counting)
    compiled = replay_log(FIXTURES / log, options=opt)
    _same_runs(python, compiled)
    assert sum(ran) > 0.9 * len(compiled.q)  # most cycles did run compiled
    if event:
        assert len(getattr(compiled, event)) > 0  # the events went through Python
    if event == "waypoints":
        assert len(compiled.waypoints) >= 2  # one advance after another, not only the first


def test_compiled_cycles_stop_where_python_stops() -> None:
    """A manipulability stop (3.39) late in the run is left to Python, which stops there."""
    from hri_tools.config import from_dict

    cfg = from_dict({"controller": {"min_manipulability": 0.048}})  # w falls below it at the end
    opt = ReplayOptions(start=15.0, ground_truth=False)
    a = replay_log(FIXTURES / "exp3_closed_loop.mcap", cfg, opt, compiled=False)
    b = replay_log(FIXTURES / "exp3_closed_loop.mcap", cfg, opt)
    assert "manipulability" in a.stop and a.stop == b.stop
    assert 1000 < len(b.q) < 2500  # stopped before the end of the log (5 s, 2500 cycles)
    _same_runs(a, b)
