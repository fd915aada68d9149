"""Metrics of a simulation run (``metrics.json`` of ``hri simulate``)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from hri_tools.control.status import count
from hri_tools.replay.claims import run_claims as run_claims  # sim_report's
from hri_tools.replay.simulate import SimulationRun

SERIES_HZ = 50.0
RECOVERY_TOL = 0.01  # m: the circle counts as tracked again under 1 cm


def _stats(x: np.ndarray) -> dict[str, float]:
    x = x[np.isfinite(x)]
    if not x.size:
        return {"rms": math.nan, "max": math.nan, "final": math.nan}
    return {"rms": float(np.sqrt(np.mean(x**2))), "max": float(x.max()), "final": float(x[-1])}


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def run_metrics(run: SimulationRun) -> dict[str, Any]:
    """Errors over time, waypoint times, minimum distances, switches, status counts,
    and whether the task was completed."""
    R = run.records
    t = R["t"]
    e_p = np.linalg.norm(R["e_p"], axis=1)
    e_o = np.linalg.norm(R["e_o"], axis=1)
    eta = R["eta"]
    step = max(1, round(1.0 / (SERIES_HZ * run.dt)))
    eta_min = np.min(eta, axis=1) if eta.size else np.full(len(t), np.inf)
    out: dict[str, Any] = {
        "scenario": run.scenario, "avoidance": run.avoidance,
        "terms": dataclasses.asdict(run.terms), "plant": run.plant, "control": run.control,
        "task": run.task["type"], "dt": run.dt, "cycles": len(t),
        "simulated_s": float(len(t) * run.dt), "stopped": run.stop or None,
        "position_error": _stats(e_p),
        "orientation_error": _stats(e_o) if run.control == "pose" else None,
    }
    # waypoints: time to reach each, from the previous one (the first from t = 0)
    if run.task["type"] == "waypoints":
        times = [w["t"] for w in run.waypoints]
        out["waypoints"] = {
            "count": run.n_waypoints, "reached": len(times),
            "times": times, "time_to_reach": list(np.diff([0.0, *times]).tolist()),
            "errors": [w["error"] for w in run.waypoints]}
    # distances: η to each segment's axis (what the method measures) and clearances
    if eta.size and np.isfinite(eta).any():
        k, j = np.unravel_index(int(np.nanargmin(eta)), eta.shape)
        clear = eta - run.segment_radii[None, :]
        out["min_link_distance"] = {
            "value": float(eta[k, j]), "t": float(t[k]), "segment": run.segment_names[j],
            "clearance": float(np.nanmin(clear)),
            "by_segment": {n: float(np.nanmin(eta[:, i]))
                           for i, n in enumerate(run.segment_names)}}
    else:
        out["min_link_distance"] = None
    d_ee = R["d_ee"]
    out["min_ee_obstacle_distance"] = (_finite(float(np.nanmin(d_ee)))
                                       if np.isfinite(d_ee).any() else None)
    out["ground_truth_min_distance"] = (_finite(float(run.truth_min.min()))
                                        if run.truth_min.size else None)
    # switches and the recovery of the tracking error after each resume
    resumes = []
    for s in run.switches:
        if s["regulating"]:
            continue
        after = np.nonzero((t >= s["t"]) & (e_p < RECOVERY_TOL))[0]
        back = float(t[after[0]] - s["t"]) if after.size else None
        resumes.append({"t": s["t"], "recovered_after": back})
    out["switches"] = [dict(s) for s in run.switches]
    out["recoveries"] = resumes
    out["status_counts"] = count(R["status"])
    out["plant_scaled_cycles"] = run.plant_scaled
    if run.task["type"] == "waypoints":
        done = out["waypoints"]["reached"] == run.n_waypoints
    else:
        done = (all(r["recovered_after"] is not None for r in resumes)
                and bool(e_p.size) and float(e_p[-1]) < RECOVERY_TOL)
    out["task_completed"] = bool(done and not run.stop)
    out["series"] = {
        "hz": SERIES_HZ, "t": t[::step].tolist(), "position_error": e_p[::step].tolist(),
        "orientation_error": e_o[::step].tolist(),
        "min_link_distance": [_finite(x) for x in eta_min[::step].tolist()],
        "ee_obstacle_distance": [_finite(x) for x in d_ee[::step].tolist()]}
    return out


def compare(with_avoidance: dict[str, Any], without: dict[str, Any]) -> dict[str, Any]:
    """Minimum link-obstacle distances with vs without avoidance, overall and per segment."""
    a, b = with_avoidance["min_link_distance"], without["min_link_distance"]
    if a is None or b is None:
        return {"min_link_distance": None}
    segs = {n: {"avoidance": v, "no_avoidance": b["by_segment"][n],
                "difference": v - b["by_segment"][n],
                "larger_with_avoidance": v > b["by_segment"][n]}
            for n, v in a["by_segment"].items()}
    return {"min_link_distance": {"avoidance": a["value"], "no_avoidance": b["value"],
                                  "difference": a["value"] - b["value"],
                                  "larger_with_avoidance": a["value"] > b["value"]},
            "by_segment": segs,
            "ground_truth_min_distance": {
                "avoidance": with_avoidance["ground_truth_min_distance"],
                "no_avoidance": without["ground_truth_min_distance"]}}
