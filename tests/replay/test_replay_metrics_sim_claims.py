"""The checks behind Table 3.1's claims (claims.run_claims): peaks at the
switches against the error elsewhere, one resolution for every distance
comparison, a circle's nearest approach inside the run."""

from __future__ import annotations

import numpy as np

from hri_tools.replay.claims import PEAK_RATIO, RESOLUTION, run_claims

PEAKS = "peaks in the position error at the switches tracking ↔ regulation; tracking resumes"


def _circle(eta: float, t_near: float = 9.0, *, peak: float = 1e-4,
            base: float = 3e-6) -> dict:
    t = np.arange(0.0, 20.0, 0.02)
    e = np.full(len(t), base)
    for s in (5.0, 12.0):
        e[(t > s) & (t < s + 0.3)] = peak
    return {"min_link_eta_m": eta, "min_link_eta_t_s": t_near, "start_s": 0.0,
            "duration_s": 20.0, "task": {"type": "circle"}, "task_completed": True,
            "stopped": None, "min_ee_obstacle_distance_m": 0.19,
            "switches": [{"t_s": 5.0}, {"t_s": 12.0}], "position_error_max_m": peak,
            "waypoints": None, "series": {"t_s": t.tolist(), "position_error_m": e.tolist()}}


def _shown(name: str, runs: dict, others: dict | None = None) -> dict[str, bool]:
    return {c["claim"]: c["shown"] for c in run_claims(name, runs, others)}


def test_peaks_at_the_switches_are_compared_with_the_error_away_from_them():
    runs = {"avoidance": _circle(0.18), "no_avoidance": _circle(0.17)}
    assert _shown("sim3", runs)[PEAKS]
    flat = {"avoidance": _circle(0.18, peak=1e-4, base=1e-4 / (0.9 * PEAK_RATIO)),
            "no_avoidance": _circle(0.17)}
    assert not _shown("sim3", flat)[PEAKS]  # as large away from the switches


def test_one_resolution_for_farther_and_for_did_not_change():
    iii = {"avoidance": _circle(0.180), "no_avoidance": _circle(0.175)}
    iv = {"avoidance": _circle(0.169), "no_avoidance": _circle(0.169)}
    v = {"avoidance": _circle(0.187), "no_avoidance": _circle(0.175)}
    others = {"sim3": iii, "sim4": iv, "sim5": v}
    vi = {"avoidance": _circle(0.175), "no_avoidance": _circle(0.169)}  # +6 mm against IV
    claim = "the EE avoidance apparently did not change the minimum link distance (against IV)"
    assert _shown("sim5", v, others)[
        "with the EE avoidance added the links moved farther than in III"]
    assert not _shown("sim6", vi, others)[claim]  # changed as much as V did against III
    same = {"avoidance": _circle(0.169 + 0.5 * RESOLUTION), "no_avoidance": _circle(0.169)}
    assert _shown("sim6", same, others)[claim]
    (c,) = [c for c in run_claims("sim6", vi, others) if c["claim"] == claim]
    assert "V against III: +7.0 mm" in c["detail"]


def test_a_circle_nearest_at_the_end_of_the_run_is_not_a_test():
    late = {"avoidance": _circle(0.18, t_near=19.98), "no_avoidance": _circle(0.17)}
    got = _shown("sim3", late)
    assert not got["(test) the nearest approach comes while the task runs, with avoidance"]
    assert got["(test) the nearest approach comes while the task runs, without avoidance"]
