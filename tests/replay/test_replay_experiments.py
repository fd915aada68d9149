"""Experiments 1-3 (§4.4) on the closed-loop fixtures: avoidance keeps the operator
farther away, and the task completes once the operator has gone."""

from __future__ import annotations

from pathlib import Path

import pytest

from hri_tools.replay.metrics import replay_metrics
from hri_tools.replay.run import ReplayOptions, replay_log

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


@pytest.mark.parametrize("name", ["exp1", "exp2", "exp3"])
def test_avoidance_keeps_the_operator_farther(name):
    log = FIXTURES / f"{name}_closed_loop.mcap"
    with_av = replay_metrics(replay_log(log))
    without = replay_metrics(replay_log(log, options=ReplayOptions(avoidance=False)))
    a = with_av["true_min_robot_obstacle_distance_m"]
    b = without["true_min_robot_obstacle_distance_m"]
    assert a > b > 0.0
    assert with_av["task_completed"] and with_av["stopped"] is None
    assert with_av["frames"]["skipped"] == 0
    if name == "exp2":
        assert with_av["waypoints"]["reached"] == with_av["waypoints"]["count"] == 4
    else:
        assert with_av["position_error_final_m"] < 0.01  # regulation / circle back < 1 cm
    if name == "exp3":
        assert with_av["switch_count"] >= 2  # tracking ↔ regulation while the operator is near
