"""Local minima (force-balance points) and the per-row claims of the simulations."""

from __future__ import annotations

import math

import numpy as np

from hri_tools.replay.claims import run_claims
from hri_tools.replay.metrics import (
    STALL_ERROR,
    STALL_TIME,
    local_minima,
    stall_error,
)


def test_a_stall_short_of_the_reference_with_the_obstacle_beyond_is_a_local_minimum():
    """K_p = 50: the EE field (≤ v_max = 0.35 m/s) balances the attraction only
    within v_max/K_p = 7 mm of the reference, so a stall 6 mm short counts; one
    with the obstacle behind the EE does not, nor a stall at the reference."""
    dt = 0.002
    t = np.arange(0, 2.0, dt)
    p = np.zeros((len(t), 3))
    p_d = np.tile([0.0, 0.0, 0.006], (len(t), 1))
    beyond = np.tile([0.0, 0.0, 0.15], (len(t), 1))
    (ep,) = local_minima(t, p, p_d, beyond, dt)
    assert ep["duration_s"] >= STALL_TIME and math.isclose(ep["error_m"], 0.006)
    assert local_minima(t, p, p_d, -beyond, dt) == []  # obstacle behind: not between
    at = np.tile([0.0, 0.0, STALL_ERROR / 2], (len(t), 1))
    assert local_minima(t, p, at, beyond, dt) == []
    assert 0.005 <= STALL_ERROR < 0.35 / 50  # the tolerance of the waypoints, < v_max/K_p


def test_the_stall_error_follows_the_gains_so_a_stiff_balance_is_still_detected():
    """K_p = 200 /s: balance points lie within v_max/K_p = 1.75 mm of the reference;
    the stall error shrinks to ¾ of that, so a stall 1.5 mm short counts (the fixed
    5 mm would never fire); the defaults keep the waypoints' 5 mm."""
    assert stall_error(k_p=50.0, v_max=0.35) == STALL_ERROR == 0.005
    err = stall_error(k_p=200.0, v_max=0.35)
    assert math.isclose(err, 0.75 * 0.35 / 200.0)
    dt = 0.002
    t = np.arange(0, 2.0, dt)
    p = np.zeros((len(t), 3))
    p_d = np.tile([0.0, 0.0, 0.0015], (len(t), 1))
    beyond = np.tile([0.0, 0.0, 0.15], (len(t), 1))
    assert local_minima(t, p, p_d, beyond, dt) == []
    (ep,) = local_minima(t, p, p_d, beyond, dt, err)
    assert math.isclose(ep["error_m"], 0.0015)


# Exp. 2's local minimum on the fixture: tests/replay/test_replay_experiments.py (it
# shares that file's replays of exp2)


def _run(eta: float, t_near: float, *, wp_end: float | None = 10.0, stop: str = "",
         d_ee: float = 0.3, switches: int = 0) -> dict:
    m = {"min_link_eta_m": None if math.isinf(eta) else eta,
         "min_link_eta_t_s": None if math.isnan(t_near) else t_near,
         "start_s": 0.0, "duration_s": 20.0,
         "task": {"type": "waypoints" if wp_end is not None else "circle"},
         "task_completed": True, "stopped": stop or None, "min_ee_obstacle_distance_m": d_ee,
         "switches": [{"t_s": 1.0}] * switches, "position_error_max_m": 0.001,
         "waypoints": None}
    if wp_end is not None:
        m["waypoints"] = {"reached": 4, "count": 4, "times_s": [1.0, 2.0, 3.0, wp_end]}
    return m


def _shown(claims: list[dict]) -> dict[str, bool]:
    return {c["claim"]: c["shown"] for c in claims}


def test_claims_follow_the_numbers():
    i = {"avoidance": _run(0.178, 5.0), "no_avoidance": _run(0.155, 1.3)}
    got = _shown(run_claims("sim1", i))
    assert all(got.values()) and len(got) == 4
    late = {"avoidance": _run(0.178, 12.0), "no_avoidance": _run(0.155, 0.0)}
    got = _shown(run_claims("sim1", late))  # after the task; the start pose
    assert not got["(test) the nearest approach comes while the task runs, with avoidance"]
    assert not got["(test) the nearest approach comes while the task runs, without avoidance"]
    same = {"avoidance": _run(0.169, 9.0, wp_end=None, switches=2),
            "no_avoidance": _run(0.169, 9.0, wp_end=None, switches=2)}
    iii = {"avoidance": _run(0.180, 9.0, wp_end=None, switches=2),
           "no_avoidance": _run(0.175, 9.0, wp_end=None, switches=2)}
    got = _shown(run_claims("sim4", same, {"sim3": iii}))
    assert not got["the links kept farther than without avoidance"]  # equal: not farther
    assert got["but not as far as in III"]
    v = {"avoidance": _run(0.187, 9.0, wp_end=None, d_ee=0.188, switches=2),
         "no_avoidance": _run(0.175, 9.0, wp_end=None, d_ee=0.181, switches=2)}
    got = _shown(run_claims("sim5", v, {"sim3": iii}))
    assert got["with the EE avoidance added the links moved farther than in III"]
    assert got["(test) an obstacle comes within ρ/3 = 0.2 m of the EE"]
    assert "with the EE avoidance added the links moved farther than in III" not in _shown(
        run_claims("sim5", v))  # the row it compares with is missing: left out
    stop = "manipulability w = 0.0009 below 0.001 at t = 0.2 s: stopped"
    s = {"avoidance": _run(math.inf, math.nan, wp_end=None, stop=stop),
         "no_avoidance": _run(math.inf, math.nan, wp_end=None, stop=stop)}
    assert _shown(run_claims("singular", s)) == {
        "near a singularity the robot is stopped for safety (end of 3.3.6)": True}
