"""Experiments 1-3 (§4.4) on the closed-loop fixtures: avoidance keeps the operator
farther away, and the task completes once the operator has gone; in Exp. 2 the hand
between the arm and a waypoint makes a local minimum."""

from __future__ import annotations

from pathlib import Path

import pytest

from hri_tools.replay.metrics import replay_metrics
from hri_tools.replay.run import ReplayOptions, replay_log

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


@pytest.fixture(scope="module")
def experiment():
    """The metrics of each experiment's whole log replayed with and without avoidance
    (ground truth on), each pair replayed once for the module: name → (with, without)."""
    done: dict[str, tuple[dict, dict]] = {}

    def metrics(name: str) -> tuple[dict, dict]:
        if name not in done:
            log = FIXTURES / f"{name}_closed_loop.mcap"
            done[name] = (replay_metrics(replay_log(log)),
                          replay_metrics(replay_log(log, options=ReplayOptions(
                              avoidance=False))))
        return done[name]

    return metrics


@pytest.mark.parametrize("name", ["exp1", "exp2", "exp3"])
def test_avoidance_keeps_the_operator_farther(name, experiment):
    with_av, without = experiment(name)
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


def test_exp2_operator_between_the_arm_and_a_waypoint_makes_a_local_minimum(experiment):
    """Exp. 2: the raised hand stalls the arm short of the last corner (with
    avoidance); the corner is reached after the hand is withdrawn; without
    avoidance there is no balance point."""
    a, b = experiment("exp2")
    assert a["local_minima"] and sum(e["duration_s"] for e in a["local_minima"]) > 2.0
    assert a["waypoints"]["reached"] == 4 and a["local_minimum_count"] == len(a["local_minima"])
    assert a["waypoints"]["times_s"][-1] > a["local_minima"][-1]["end_s"]  # resumed after
    assert b["local_minima"] == []
    assert b["waypoints"]["times_s"][-1] < a["local_minima"][-1]["end_s"]
