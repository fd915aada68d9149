"""Claims of a run in which something was never seen (no obstacle, no approach):
reported as not shown, never a crash on a missing number."""

from __future__ import annotations

from hri_tools.replay.claims import EXPERIMENT_CLAIMS, experiment_claims, run_claims


def _run(d_ee: float | None) -> dict:
    return {"min_link_eta_m": 0.18, "min_link_eta_t_s": 5.0, "start_s": 0.0,
            "duration_s": 20.0, "task": {"type": "circle"}, "task_completed": True,
            "stopped": None, "min_ee_obstacle_distance_m": d_ee, "switches": [],
            "position_error_max_m": 0.001, "waypoints": None}


def test_sim5_without_an_obstacle_near_the_ee_is_not_shown_and_does_not_crash():
    got = run_claims("sim5", {"avoidance": _run(None), "no_avoidance": _run(None)})
    (near,) = [c for c in got if c["claim"].startswith("(test) an obstacle comes within")]
    assert near["shown"] is False and near["detail"] == "no obstacle seen"


def _exp(t_min: float | None, d: float | None) -> dict:
    return {"true_min_robot_obstacle_distance_m": d, "true_min_robot_obstacle_t_s": t_min,
            "task_completed": True, "position_error_final_m": 0.001,
            "switch_count": 0, "regulating_s": 0.0, "local_minima": [],
            "start_s": 0.0, "duration_s": 10.0, "waypoints": None}


def test_experiment_claims_without_ground_truth_are_not_shown():
    runs = {"avoidance": _exp(None, None), "no_avoidance": _exp(None, None)}
    got = {c["claim"]: (c["shown"], c["detail"]) for c in experiment_claims("exp1", runs)}
    assert got[EXPERIMENT_CLAIMS["exp1"]][0] is False
    assert "none" in got[EXPERIMENT_CLAIMS["exp1"]][1]
    ok, how = got["(test) the nearest approach comes while the task runs"]
    assert ok is False and how.startswith("no approach")
    runs = {"avoidance": _exp(2.0, 0.3), "no_avoidance": _exp(2.0, 0.2)}
    got = {c["claim"]: c["shown"] for c in experiment_claims("exp1", runs)}
    assert got["the operator is kept farther than without avoidance"]
    assert got["(test) the nearest approach comes while the task runs"]
    runs = {"avoidance": _exp(0.05, 0.3), "no_avoidance": _exp(2.0, 0.2)}
    got = {c["claim"]: c["shown"] for c in experiment_claims("exp1", runs)}
    assert not got["(test) the nearest approach comes while the task runs"]  # start pose
    assert experiment_claims("sim1", runs) == []
