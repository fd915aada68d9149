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
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.config import Config
from hri_tools.control.status import count
from hri_tools.replay.metrics_common import (
    NO_CYCLES,
    NO_OBSTACLE,
    error_stats,
    link_distances,
    min_distance,
    put,
    r12,
    recoveries,
    rotation_angle,
    series,
    switches,
    task_completed,
    waypoints,
)
from hri_tools.robot import limit_margin, load_robot

if TYPE_CHECKING:  # the simulation's metrics import this module without the replay's loop
    from hri_tools.replay.run import ReplayRun

Array = NDArray[np.float64]
SERIES_HZ = 20.0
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
POSITION_ONLY = "position control: the orientation is not a task"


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
            out.append({"start_s": r12(t[k]), "end_s": r12(t[j]),
                        "duration_s": r12(t[j] - t[k]),
                        "error_m": r12(float(en[k:j + 1].mean()))})
        k = j + 1
    return out


def _options(run: ReplayRun, method: str) -> dict[str, Any]:
    """The options the run used, units in the names; ``method`` and ``plant``
    resolved as the replay resolved them."""
    o = run.options
    plant = o.plant_mode or run.metadata.get("plant_mode") or "inner_loop"
    return {"method": method, "task": o.task, "avoidance": o.avoidance,
            "start_s": o.start, "end_s": o.end, "remove_at": o.remove_at,
            "extrinsics_file": o.extrinsics, "plant": plant,
            "joint_tolerance_ms": o.tolerance_ms, "ground_truth": o.ground_truth}


def _frames(run: ReplayRun) -> dict[str, Any]:
    f = run.frames
    return {"processed": len(f.t), "skipped": len(run.skipped),
            "skipped_reasons": sorted({r for _, r in run.skipped}),
            "points_median": int(np.median(f.n_points)) if f.n_points else None,
            "isolated_total": int(sum(f.isolated)), "isolated_max": max(f.isolated, default=0),
            "isolated_per_frame": [{"t_s": r12(t_f), "count": int(n)}
                                   for t_f, n in zip(f.t, f.isolated, strict=True) if n]}


def _truth(out: dict[str, Any], run: ReplayRun) -> None:
    """The true distances (between the replayed robot's collision geometry and the
    rebuilt obstacles, 20 Hz, :meth:`hri_tools.sim.plant.Plant.closest_distances`): the
    whole robot and the controlled chain, each with its instant."""
    if run.truth_t.size:
        reason = "the distance was never finite (no collision geometry on these links)"
    elif not run.options.ground_truth:
        reason = "ground truth switched off (ReplayOptions.ground_truth)"
    elif run.metadata.get("source") not in ("sim", "urdf_log"):
        reason = "the log is not from the simulator (metadata source: sim or urdf_log)"
    else:
        reason = ("the log's scenario is not a bundled one with these obstacles, or has "
                  "no obstacles")
    for key, d in (("robot", run.truth_min_robot), ("chain", run.truth_min_chain)):
        finite = np.isfinite(d)
        v = r12(d[finite].min()) if finite.any() else None
        put(out, f"true_min_{key}_obstacle_distance_m", v, reason)
        put(out, f"true_min_{key}_obstacle_t_s",
            r12(run.truth_t[int(np.nanargmin(np.where(finite, d, np.nan)))])
            if v is not None else None, reason)
    out["true_distance_rate_hz"] = (r12(1.0 / float(np.median(np.diff(run.truth_t))))
                                    if run.truth_t.size > 1 else None)


def replay_metrics(run: ReplayRun, *, config: Config | None = None) -> dict[str, Any]:
    """One run's entry of ``metrics.json`` (schema: ``metrics.schema.json``, run;
    docs/metrics.md). ``config`` is the configuration the run used (default: the
    defaults, as :func:`~hri_tools.replay.run.replay_log`): it resolves
    ``options.method`` when the options left it to the configuration."""
    cfg = config if config is not None else Config()
    R = run.records
    t = R["t"] if len(R.get("t", [])) else np.zeros(0)
    n_seg = len(run.segment_names)
    e_p = np.linalg.norm(R["e_p"], axis=1) if t.size else np.zeros(0)
    e_o = rotation_angle(np.linalg.norm(R["e_o"], axis=1)) if t.size else np.zeros(0)
    eta = R["eta"] if t.size else np.zeros((0, n_seg))
    d_ee = R["d_ee"] if t.size else np.zeros(0)
    regulating = R["regulating"].astype(bool) if t.size else np.zeros(0, bool)
    pose = run.task.get("control") == "pose"
    out: dict[str, Any] = {
        "label": run.label, "options": _options(run, run.options.method or cfg.filter.method),
        "task": run.task, "task_source": run.task_source,
        "control": run.task.get("control", cfg.controller.task),
        "terms": dataclasses.asdict(run.terms), "chain": run.chain,
        "extrinsics": run.extrinsics, "dt_s": r12(run.dt), "cycles": int(t.size),
        "start_s": r12(run.t0), "duration_s": r12(t.size * run.dt),
        "stopped": run.stop or None, "truncated": run.truncated or None,
        "frames": _frames(run),
    }
    error_stats(out, "position_error", unit="m", values=e_p, reason=NO_CYCLES)
    error_stats(out, "orientation_error", unit="rad", values=e_o if pose else np.zeros(0),
                reason=NO_CYCLES if pose else POSITION_ONLY)
    out["regulating_s"] = r12(float(regulating.sum()) * run.dt)
    link_distances(out, t=t, eta=eta, radii=run.segment_radii, names=run.segment_names)
    min_distance(out, "min_ee_obstacle_distance_m", d_ee,
                 NO_CYCLES if not t.size else NO_OBSTACLE)
    _truth(out, run)
    out["switches"] = switches(run.switches)
    out["switch_count"] = len(run.switches)
    out["recoveries"] = recoveries(t, e_p, run.switches)
    out["status_counts"] = count(R["status"]) if t.size else {}
    model = load_robot(run.robot)
    chain = model.chain(run.chain)
    if t.size:
        idx = model.chain_indices(run.chain)
        m = limit_margin(run.q[:, idx], chain.lower, chain.upper).min(axis=0)
        out["joint_limit_margin_fraction"] = {n: r12(v) for n, v in
                                              zip(chain.joint_names, m, strict=True)}
    else:
        put(out, "joint_limit_margin_fraction", None, NO_CYCLES)
    tol = float(run.task.get("tolerance", WAYPOINT_TOL)) if run.task["type"] == "waypoints" \
        else WAYPOINT_TOL
    err = stall_error(k_p=run.k_p, v_max=run.v_max, tolerance=tol)
    out["local_minimum_error_m"] = r12(err)
    out["local_minima"] = (local_minima(t, R["p"], R["p_d"], _nearest_points(run), run.dt, err)
                           if t.size else [])
    out["local_minimum_count"] = len(out["local_minima"])
    if run.task["type"] == "waypoints":
        out["waypoints"] = waypoints(run.waypoints, run.n_waypoints)
    else:
        put(out, "waypoints", None, f"the task is {run.task['type']}, not waypoints")
    out["task_completed"] = task_completed(task_type=run.task["type"], e_p=e_p,
                                           reached=len(run.waypoints), count=run.n_waypoints,
                                           stopped=run.stop)
    step = max(1, round(1.0 / (SERIES_HZ * run.dt)))
    clear_min = (np.min(eta - run.segment_radii[None, :], axis=1) if eta.size
                 else np.zeros(0))
    eta_min = np.min(eta, axis=1) if eta.size else np.zeros(0)
    out["series"] = {"rate_hz": SERIES_HZ, "t_s": series(t, step),
                     "position_error_m": series(e_p, step),
                     "orientation_error_rad": series(e_o, step) if pose else [],
                     "min_link_eta_m": series(eta_min, step),
                     "min_link_clearance_m": series(clear_min, step),
                     "ee_obstacle_distance_m": series(d_ee, step),
                     "true_t_s": series(run.truth_t, 1),
                     "true_min_robot_obstacle_distance_m": series(run.truth_min_robot, 1),
                     "true_min_chain_obstacle_distance_m": series(run.truth_min_chain, 1)}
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
