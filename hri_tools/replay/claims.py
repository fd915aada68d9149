"""Whether a run shows what the dissertation says: Table 3.1's rows (§3.3) for
``hri simulate`` and Experiments 1-3 (§4.4) for ``hri replay``, computed from
their ``metrics.json`` runs. Each claim is ``{"claim", "shown", "detail"}``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

# ------------------------------------------------------------------ simulations
NEAR_EE = 0.2  # m: ρ/3, where v_mag is 98% of v_max
# One resolution for every comparison of distances ("farther", "not as far",
# "did not change"): 1 mm, ten times the circle runs' largest tracking error
# (‖e_p‖ ≤ 0.1 mm in III-VI without the EE field); a smaller difference could
# come from how the arm tracks, not from the avoidance. The runs are
# deterministic, so it is not a noise margin.
RESOLUTION = 1e-3  # m
START = 0.1  # s: a minimum before this is the start pose's, not the task's
END = 0.1  # s: a minimum in the last END s of a run is cut off by its length
SWITCH_WINDOW = 0.5  # s: the error "at a switch" is its peak within this after it
PEAK_RATIO = 2.0  # a peak: > this × the 95th percentile of the error away from switches

#: Table 3.1's rows: what the dissertation says of each (§3.3), and the singular stop
CLAIMS: dict[str, tuple[str, ...]] = {
    "sim1": ("the task was completed and the waypoints reached",
             "the links kept farther from the obstacles than without avoidance"),
    "sim2": ("the task was completed and the waypoints reached",
             "the links kept farther from the obstacles than without avoidance",
             "with the orientation controlled the links move away less than in I"),
    "sim3": ("peaks in the position error at the switches tracking ↔ regulation; "
             "tracking resumes",
             "the links kept farther from the obstacles than without avoidance"),
    "sim4": ("the links kept farther than without avoidance",
             "but not as far as in III"),
    "sim5": ("with the EE avoidance added the links moved farther than in III",),
    "sim6": ("the EE avoidance apparently did not change the minimum link distance "
             "(against IV)",),
    "singular": ("near a singularity the robot is stopped for safety (end of 3.3.6)",),
}


def _near(m: dict[str, Any]) -> float:
    """The run's minimum η (m; inf when no obstacle was seen)."""
    v = m["min_link_eta_m"]
    return math.inf if v is None else float(v)


def _task_end(m: dict[str, Any]) -> float:
    """When the task ends (s): its last waypoint, or the end of the run."""
    wp = m.get("waypoints")
    if wp and wp["reached"] == wp["count"] and wp["times_s"]:
        return float(wp["times_s"][-1])
    return float(m["start_s"] + m["duration_s"])


def _switch_peaks(m: dict[str, Any]) -> tuple[list[float], float]:
    """‖e_p‖'s peak (m) within SWITCH_WINDOW after each switch, and the 95th
    percentile (m) of ‖e_p‖ away from every switch (after START), from the 50 Hz
    series; NaN when a part has no sample."""
    t = np.asarray(m["series"]["t_s"], dtype=float)
    e = np.asarray([np.nan if v is None else v for v in m["series"]["position_error_m"]],
                   dtype=float)
    ts = np.array([float(s["t_s"]) for s in m["switches"]])
    peaks = []
    near = np.zeros(len(t), dtype=bool)
    for x in ts:
        w = (t >= x - 2 * START) & (t <= x + SWITCH_WINDOW)
        near |= w
        peaks.append(float(e[w].max()) if w.any() else math.nan)
    away = (~near) & (t > START) & np.isfinite(e)
    return peaks, float(np.percentile(e[away], 95)) if away.any() else math.nan


def _claim(text: str, shown: bool, detail: str) -> dict[str, Any]:
    return {"claim": text, "shown": bool(shown), "detail": detail}


def run_claims(name: str, runs: dict[str, Any],
               others: dict[str, dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """Whether this run shows each claim of :data:`CLAIMS` for scenario ``name``
    (``runs``: its ``avoidance`` and ``no_avoidance`` metrics), and the conditions
    that make it a test: the nearest approach comes while the task runs (not the
    start pose; for waypoints not after the last one; for a circle, tracked to the
    end of the run, not in its last END s either, where the run's length would
    decide it); in V and VI an obstacle comes within ρ/3 of the EE. Distances
    are compared at RESOLUTION (1 mm); a peak at a switch is > PEAK_RATIO × the
    error away from the switches. Claims against another row (II against I, IV and V against III, VI
    against IV) need that row's runs in ``others`` (name → runs); without it they
    are left out."""
    others = others or {}
    a, b = runs.get("avoidance"), runs.get("no_avoidance")
    out: list[dict[str, Any]] = []
    if a is None or b is None:
        return out
    texts = CLAIMS.get(name, ())
    da, db = _near(a), _near(b)
    farther = (da > db + RESOLUTION, f"min η {da:.4f} m with, {db:.4f} m without")

    def other(row: str) -> dict[str, Any] | None:
        return others.get(row, {}).get("avoidance")

    for text in texts:
        if text.startswith("the task was completed"):
            m = a.get("waypoints") or {}
            out.append(_claim(text, a["task_completed"],
                              f"{m.get('reached', 0)}/{m.get('count', 0)} waypoints"))
        elif text.startswith("the links kept farther"):
            out.append(_claim(text, *farther))
        elif text.startswith("with the orientation controlled"):
            i = others.get("sim1")
            if i is not None:
                gain, gain_i = da - db, _near(i["avoidance"]) - _near(i["no_avoidance"])
                out.append(_claim(text, gain < gain_i - RESOLUTION,
                                  f"gain {1e3 * gain:.1f} mm against I's {1e3 * gain_i:.1f} mm"))
        elif text.startswith("peaks in the position error"):
            n = len(a["switches"])
            peaks, away = _switch_peaks(a) if "series" in a else ([], math.nan)
            peaked = bool(peaks) and all(p > PEAK_RATIO * away for p in peaks)
            out.append(_claim(text, n >= 2 and peaked and a["task_completed"],
                              f"{n} switches; ‖e_p‖ peak within {SWITCH_WINDOW:g} s of each: "
                              + (", ".join(f"{1e3 * p:.3f}" for p in peaks) or "none")
                              + f" mm, against {1e3 * away:.3f} mm (95th percentile) away "
                              f"from them; tracking recovered: {a['task_completed']}"))
        elif text == "but not as far as in III":
            iii = other("sim3")
            if iii is not None:
                out.append(_claim(text, da < _near(iii) - RESOLUTION,
                                  f"{da:.4f} m against III's {_near(iii):.4f} m"))
        elif text.startswith("with the EE avoidance added"):
            iii = other("sim3")
            if iii is not None:
                out.append(_claim(text, da > _near(iii) + RESOLUTION,
                                  f"{da:.4f} m against III's {_near(iii):.4f} m"))
        elif text.startswith("the EE avoidance apparently"):
            iv = other("sim4")
            if iv is not None:
                change = da - _near(iv)
                v, iii = other("sim5"), other("sim3")
                ref = (f"; V against III: {1e3 * (_near(v) - _near(iii)):+.1f} mm"
                       if v is not None and iii is not None else "")
                out.append(_claim(text, abs(change) <= RESOLUTION,
                                  f"{da:.4f} m against IV's {_near(iv):.4f} m: "
                                  f"{1e3 * change:+.1f} mm (unchanged: within "
                                  f"{1e3 * RESOLUTION:g} mm){ref}"))
        elif text.startswith("near a singularity"):
            stopped = [m["stopped"] or "" for m in (a, b)]
            out.append(_claim(text, all("manipulability" in s for s in stopped),
                              stopped[0] or "not stopped"))
    if name != "singular":
        for label, m in (("with", a), ("without", b)):
            t = math.nan if m["min_link_eta_t_s"] is None else float(m["min_link_eta_t_s"])
            end = _task_end(m)
            if m["task"]["type"] == "waypoints":  # after the start pose, before the last waypoint
                ok, until = START < t <= end, f"task until {end:.2f} s"
            else:  # a circle runs to the end: a minimum inside the run, not at its ends
                ok = START < t < end - END
                until = f"circle tracked until the end, {end:.2f} s: not in its first or last " \
                        f"{START:g} s"
            out.append(_claim(f"(test) the nearest approach comes while the task runs, {label} "
                              "avoidance", ok, f"at {t:.2f} s, {until}"))
    if name in ("sim5", "sim6"):
        d = a["min_ee_obstacle_distance_m"]
        out.append(_claim("(test) an obstacle comes within ρ/3 = 0.2 m of the EE",
                          d is not None and d < NEAR_EE,
                          "no obstacle seen" if d is None else f"nearest {d:.3f} m"))
    return out


# ------------------------------------------------------------------ experiments
#: §4.4: what the dissertation says of each experiment
EXPERIMENT_CLAIMS = {
    "exp1": "regulation at p_0 while the operator approaches: the arm reacts (keeps "
            "farther than without avoidance) and regulates p_0 again",
    "exp2": "the four waypoints while the operator keeps approaching: reached",
    "exp3": "circle tracking while the operator approaches: tracking switches to "
            "regulation and back (§3.4) and resumes",
}
MINIMA = ("force-balance points (local minima) occur when the operator stands between "
          "the robot and its reference; the task resumes when they leave")


def _mm(v: float | None) -> str:
    return "none" if v is None else f"{1e3 * v:.1f} mm"


def _farther(ta: float | None, tb: float | None) -> bool:
    """Farther with avoidance than without (no distance: no obstacle, not shown)."""
    return ta is not None and tb is not None and ta > tb


def experiment_claims(name: str, runs: dict[str, Any]) -> list[dict[str, Any]]:
    """Whether one experiment's replay (``runs``: its ``avoidance`` and
    ``no_avoidance`` metrics) shows :data:`EXPERIMENT_CLAIMS` ``[name]`` and
    :data:`MINIMA`, and the test's condition: the nearest approach (ground truth)
    comes while the task runs, after the start pose (START) and before the task
    ends. Empty for a name that is not an experiment or without both runs."""
    a, b = runs.get("avoidance"), runs.get("no_avoidance")
    if name not in EXPERIMENT_CLAIMS or a is None or b is None:
        return []
    ta = a["true_min_robot_obstacle_distance_m"]
    tb = b["true_min_robot_obstacle_distance_m"]
    if name == "exp1":
        ok = _farther(ta, tb) and a["task_completed"]
        how = f"true min {_mm(ta)} with, {_mm(tb)} without; final ‖e_p‖ " \
              f"{_mm(a['position_error_final_m'])}"
    elif name == "exp2":
        wp = a["waypoints"]
        ok = wp["reached"] == wp["count"] == 4
        how = f"{wp['reached']}/{wp['count']} at {', '.join(f'{x:.2f}' for x in wp['times_s'])} s"
    else:
        ok = a["switch_count"] >= 2 and a["task_completed"]
        how = f"{a['switch_count']} switches, {a['regulating_s']:.1f} s regulating, final " \
              f"‖e_p‖ {_mm(a['position_error_final_m'])}"
    out = [_claim(EXPERIMENT_CLAIMS[name], ok, how),
           _claim("the operator is kept farther than without avoidance", _farther(ta, tb),
                  f"{_mm(ta)} against {_mm(tb)}")]
    t_near, end = a["true_min_robot_obstacle_t_s"], _task_end(a)
    start = float(a["start_s"]) + START
    out.append(_claim("(test) the nearest approach comes while the task runs",
                      t_near is not None and start < t_near <= end,
                      ("no approach" if t_near is None else f"at {t_near:.2f} s")
                      + f", task until {end:.2f} s"))
    mins = a["local_minima"]
    resumed = bool(mins) and a["task_completed"] and (
        not a.get("waypoints") or a["waypoints"]["times_s"][-1] >= mins[-1]["end_s"])
    how = ("; ".join(f"{e['start_s']:.2f}-{e['end_s']:.2f} s, "
                     f"{1e3 * e['error_m']:.1f} mm short"
                     for e in mins) or "none detected")
    out.append(_claim(MINIMA, resumed, how))
    return out
