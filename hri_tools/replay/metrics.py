"""Metrics of a replay: distances (cloud and ground truth), errors, regulation
time, switches, status counts, joint-limit margins, local-minimum episodes.

A local minimum (§4.4) is a stall short of the reference with the obstacle
between: at a balance point the attraction cancels the EE field, K_p e_p = −f_r,
and ‖f_r‖ ≤ v_max, so a balance point is never more than v_max/K_p from the
reference (7 mm with the defaults). The stall error (:func:`stall_error`) is
therefore taken from the run's configuration: the waypoints' tolerance (a stall
within it counts as reached), capped at STALL_FRACTION = 3/4 of v_max/K_p so that
the top quarter of the field's range stays detectable for any K_p. What it can
detect: balance points with ‖f_r‖ ≥ K_p · stall error; with the defaults (5 mm,
K_p = 50 /s, v_max = 0.35 m/s) ‖f_r‖ ≥ 0.25 m/s, i.e. an obstacle within
0.27 m of the end effector (v_mag, eq. (3.48), with ρ = 0.6 m, b = 9). A balance
with the obstacle farther is too close to the reference to tell from tracking.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools import __version__
from hri_tools.control.status import count
from hri_tools.replay.run import ReplayRun
from hri_tools.robot import limit_margin, load_robot

Array = NDArray[np.float64]
SERIES_HZ = 20.0
DONE_TOL = 0.01  # m: "regulation error < 1 cm", "circle tracked"
STALL_SPEED = 0.005  # m/s: the end effector counts as stalled below this speed
STALL_TIME = 0.5  # s: ... for at least this long
WAYPOINT_TOL = 0.005  # m: the waypoints' default tolerance (replay.tasks)
STALL_FRACTION = 0.75  # of v_max / K_p, the largest balance error (module doc)


def stall_error(*, k_p: float, v_max: float, tolerance: float = WAYPOINT_TOL) -> float:
    """The distance (m) from its reference beyond which a stalled end effector is at
    a local minimum: min(``tolerance`` (m), STALL_FRACTION · ``v_max`` (m/s) /
    ``k_p`` (1/s)) (module doc)."""
    return min(float(tolerance), STALL_FRACTION * float(v_max) / float(k_p))


STALL_ERROR = stall_error(k_p=50.0, v_max=0.35)  # m: the defaults' (5 mm)
BETWEEN_COS = np.cos(np.radians(60.0))  # obstacle within 60° of the line to the reference


def _r(x: float) -> float | None:
    """A float for JSON: finite values rounded to 1e-12, None otherwise (stable text)."""
    x = float(x)
    return round(x, 12) if np.isfinite(x) else None


def _stats(x: Array) -> dict[str, float | None]:
    if x.size == 0:
        return {"final": None, "max": None, "rms": None}
    return {"final": _r(x[-1]), "max": _r(np.max(x)), "rms": _r(np.sqrt(np.mean(x * x)))}


def local_minima(t: Array, p: Array, p_d: Array, obstacle: Array, dt: float,
                 error: float = STALL_ERROR) -> list[dict[str, float]]:
    """Episodes where the end effector stalls (speed < STALL_SPEED for ≥ STALL_TIME)
    away from its reference (‖e_p‖ > ``error``, m: :func:`stall_error` of the
    run's gains; default the defaults') with the nearest obstacle point
    between it and the reference (within 60° of the line to it): the force-balance
    points of §4.4. ``obstacle`` (T, 3) is the nearest obstacle point per cycle
    (NaN when there is none)."""
    if len(t) < 3:
        return []
    v = np.linalg.norm(np.gradient(p, dt, axis=0), axis=1)
    e = p_d - p
    en = np.linalg.norm(e, axis=1)
    to_o = obstacle - p
    on = np.linalg.norm(to_o, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.einsum("ij,ij->i", e, to_o) / (en * on)
    flag = (v < STALL_SPEED) & (en > error) & np.nan_to_num(cos > BETWEEN_COS)
    out = []
    k = 0
    n = len(t)
    while k < n:
        if not flag[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and flag[j + 1]:
            j += 1
        if t[j] - t[k] >= STALL_TIME:
            out.append({"start": _r(t[k]), "end": _r(t[j]), "duration": _r(t[j] - t[k]),
                        "error": _r(float(en[k:j + 1].mean()))})
        k = j + 1
    return out


def replay_metrics(run: ReplayRun, config_digest: str) -> dict[str, Any]:
    """Everything ``metrics.json`` holds for one replay."""
    R = run.records
    t = R["t"] if len(R.get("t", [])) else np.zeros(0)
    e_p = np.linalg.norm(R["e_p"], axis=1) if t.size else np.zeros(0)
    e_o = np.linalg.norm(R["e_o"], axis=1) if t.size else np.zeros(0)
    eta = R["eta"] if t.size else np.zeros((0, len(run.segment_names)))
    d_ee = R["d_ee"] if t.size else np.zeros(0)
    regulating = R["regulating"].astype(bool) if t.size else np.zeros(0, bool)
    out: dict[str, Any] = {
        "hri_version": __version__, "config_digest": config_digest,
        "log": Path(run.log).name,
        "options": dataclasses.asdict(run.options), "task": run.task,
        "terms": dataclasses.asdict(run.terms), "chain": run.chain,
        "extrinsics": run.extrinsics, "start_s": _r(run.t0), "dt": run.dt,
        "cycles": int(t.size), "replayed_s": _r(t.size * run.dt),
        "stopped": run.stop or None, "truncated": run.truncated or None,
        "frames": {"processed": len(run.frames.t), "skipped": len(run.skipped),
                   "skipped_reasons": sorted({r for _, r in run.skipped}),
                   "points_median": (int(np.median(run.frames.n_points))
                                     if run.frames.n_points else None),
                   "isolated_total": int(sum(run.frames.isolated)),
                   "isolated_max": max(run.frames.isolated, default=0),
                   "isolated_per_frame": [[_r(t_f), int(n)] for t_f, n
                                          in zip(run.frames.t, run.frames.isolated, strict=True)
                                          if n]},
        "position_error": _stats(e_p),
        "orientation_error": _stats(e_o) if run.task.get("control") == "pose" else None,
        "regulating_s": _r(float(regulating.sum()) * run.dt),
    }
    # distances from the cloud: η to each segment's axis; clearance = η − radius
    if eta.size and np.isfinite(eta).any():
        clear = eta - run.segment_radii[None, :]
        k, j = np.unravel_index(int(np.nanargmin(clear)), clear.shape)
        out["min_link_clearance"] = {
            "value": _r(clear[k, j]), "t": _r(t[k]), "segment": run.segment_names[j],
            "by_segment": {n: _r(np.nanmin(clear[:, i]))
                           for i, n in enumerate(run.segment_names)}}
    else:
        out["min_link_clearance"] = None
    out["min_ee_obstacle_distance"] = (_r(np.nanmin(d_ee))
                                       if d_ee.size and np.isfinite(d_ee).any() else None)
    out["ground_truth"] = None
    if run.truth_t.size:
        out["ground_truth"] = {
            "min_robot_obstacle": _r(run.truth_min_robot.min()),
            "min_chain_obstacle": _r(run.truth_min_chain.min()),
            "t_min": _r(run.truth_t[int(np.argmin(run.truth_min_robot))])}
    out["switches"] = [{k: (_r(v) if isinstance(v, float) else v) for k, v in s.items()}
                       for s in run.switches]
    out["switch_count"] = len(run.switches)
    out["status_counts"] = count(R["status"]) if t.size else {}
    model = load_robot()
    chain = model.chain(run.chain)
    if t.size:
        idx = model.chain_indices(run.chain)
        m = limit_margin(run.q[:, idx], chain.lower, chain.upper).min(axis=0)
        out["joint_limit_margin"] = {n: _r(v) for n, v in zip(chain.joint_names, m,
                                                               strict=True)}
    else:
        out["joint_limit_margin"] = None
    nearest = _nearest_points(run)
    tol = float(run.task.get("tolerance", WAYPOINT_TOL)) if run.task["type"] == "waypoints" \
        else WAYPOINT_TOL
    err = stall_error(k_p=run.k_p, v_max=run.v_max, tolerance=tol)
    out["local_minimum_error"] = _r(err)
    out["local_minima"] = (local_minima(t, R["p"], R["p_d"], nearest, run.dt, err)
                           if t.size else [])
    if run.task["type"] == "waypoints":
        out["waypoints"] = {"count": run.n_waypoints, "reached": len(run.waypoints),
                            "times": [_r(w["t"]) for w in run.waypoints]}
        done = len(run.waypoints) == run.n_waypoints
    else:
        done = bool(e_p.size) and float(e_p[-1]) < DONE_TOL
    out["task_completed"] = bool(done and not run.stop)
    step = max(1, round(1.0 / (SERIES_HZ * run.dt)))
    clear_min = (np.min(eta - run.segment_radii[None, :], axis=1) if eta.size
                 else np.zeros(0))
    out["series"] = {"hz": SERIES_HZ, "t": [_r(x) for x in t[::step]],
                     "position_error": [_r(x) for x in e_p[::step]],
                     "orientation_error": [_r(x) for x in e_o[::step]],
                     "min_link_clearance": [_r(x) for x in clear_min[::step]],
                     "ee_obstacle_distance": [_r(x) for x in d_ee[::step]],
                     "truth_t": [_r(x) for x in run.truth_t],
                     "truth_min_robot": [_r(x) for x in run.truth_min_robot]}
    return out


def _nearest_points(run: ReplayRun) -> Array:
    """Per cycle, the obstacle point nearest the end effector in the latest frame
    (NaN before the first frame or when a frame had no points)."""
    t = run.records["t"] if len(run.records.get("t", [])) else np.zeros(0)
    out = np.full((len(t), 3), np.nan)
    if not run.frames.t:
        return out
    k = np.searchsorted(np.array(run.frames.t), t + 1e-12, side="right") - 1
    near = np.array(run.frames.nearest)
    ok = k >= 0
    out[ok] = near[k[ok]]
    return out


def comparison(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """Two replays side by side: distances and task outcome."""
    def g(m: dict[str, Any], *keys: str) -> Any:
        for k in keys:
            if m is None:
                return None
            m = m.get(k)
        return m
    return {
        "min_link_clearance": [g(a, "min_link_clearance", "value"),
                               g(b, "min_link_clearance", "value")],
        "min_ee_obstacle_distance": [a["min_ee_obstacle_distance"],
                                     b["min_ee_obstacle_distance"]],
        "ground_truth_min_robot_obstacle": [g(a, "ground_truth", "min_robot_obstacle"),
                                            g(b, "ground_truth", "min_robot_obstacle")],
        "task_completed": [a["task_completed"], b["task_completed"]],
        "final_position_error": [g(a, "position_error", "final"),
                                 g(b, "position_error", "final")],
    }
