"""Metrics of a simulation run (a run of ``hri simulate``'s ``metrics.json``), in
the schema of a replay's (``metrics.schema.json``; docs/metrics.md): the fields
that only a log has (frames, extrinsics, the whole robot's true distance) are
null with their reason."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from hri_tools.config import Config
from hri_tools.control.status import count
from hri_tools.replay.claims import run_claims as run_claims  # sim_report's
from hri_tools.replay.metrics import POSITION_ONLY, WAYPOINT_TOL, local_minima, stall_error
from hri_tools.replay.metrics_common import (
    NO_CYCLES,
    NO_OBSTACLE,
    NO_TASK_OPTION,
    comparison,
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
from hri_tools.replay.simulate import SimulationRun
from hri_tools.robot import limit_margin, load_robot

SERIES_HZ = 50.0
TRUTH_HZ = 20.0  # simulate.TRUTH_EVERY cycles at 500 Hz
NO_LOG = "a simulation reads no log"
POINT_OBSTACLES = "a simulation sees point obstacles directly: no depth frames, no filter"
CHAIN_ONLY = "hri simulate measures the controlled chain's links only"

__all__ = ["compare", "run_claims", "run_metrics"]


def _nearest(p: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Per cycle, the obstacle centre nearest the end effector (NaN without any)."""
    if centres.size == 0:
        return np.full_like(p, np.nan)
    d = np.linalg.norm(centres - p[:, None, :], axis=2)
    return centres[np.arange(len(p)), np.argmin(d, axis=1)]


def run_metrics(run: SimulationRun, *, chain: str | None = None,
                config: Config | None = None) -> dict[str, Any]:
    """One run's entry of ``metrics.json``: errors, waypoint times, distances,
    switches and recoveries, status counts, joint-limit margins, local minima,
    whether the task was completed, and the 50 Hz series. ``chain`` is the
    scenario's controlled chain (default: the bundled scenario's); ``config`` the
    configuration of the run (default: the defaults), for the stall error."""
    if chain is None:
        from hri_tools.sim.scenarios import load_scenario

        chain = load_scenario(run.scenario).chain
    cfg = config if config is not None else Config()
    R = run.records
    t = R["t"]
    e_p = np.linalg.norm(R["e_p"], axis=1)
    pose = run.control == "pose"
    e_o = rotation_angle(np.linalg.norm(R["e_o"], axis=1))
    eta = R["eta"]
    out: dict[str, Any] = {
        "label": "with avoidance" if run.avoidance else "without avoidance",
        "options": {"method": None, "method_null_reason": POINT_OBSTACLES,
                    "task": None, "task_null_reason": NO_TASK_OPTION,
                    "avoidance": run.avoidance, "plant": run.plant},
        "task": run.task, "control": run.control, "terms": dataclasses.asdict(run.terms),
        "chain": chain, "dt_s": r12(run.dt), "cycles": len(t), "start_s": 0.0,
        "duration_s": r12(len(t) * run.dt), "stopped": run.stop or None, "truncated": None,
    }
    put(out, "extrinsics", None, POINT_OBSTACLES)
    put(out, "frames", None, POINT_OBSTACLES)
    error_stats(out, "position_error", unit="m", values=e_p, reason=NO_CYCLES)
    error_stats(out, "orientation_error", unit="rad", values=e_o if pose else np.zeros(0),
                reason=NO_CYCLES if pose else POSITION_ONLY)
    out["regulating_s"] = r12(float(R["regulating"].astype(bool).sum()) * run.dt)
    link_distances(out, t=t, eta=eta, radii=run.segment_radii, names=run.segment_names)
    min_distance(out, "min_ee_obstacle_distance_m", R["d_ee"],
                 NO_CYCLES if not len(t) else NO_OBSTACLE)
    put(out, "true_min_robot_obstacle_distance_m", None, CHAIN_ONLY)
    put(out, "true_min_robot_obstacle_t_s", None, CHAIN_ONLY)
    finite = np.isfinite(run.truth_min)
    reason = "the scenario has no obstacles"
    put(out, "true_min_chain_obstacle_distance_m",
        r12(run.truth_min[finite].min()) if finite.any() else None, reason)
    put(out, "true_min_chain_obstacle_t_s",
        r12(run.truth_t[finite][np.argmin(run.truth_min[finite])]) if finite.any() else None,
        reason)
    out["true_distance_rate_hz"] = TRUTH_HZ if run.truth_t.size else None
    out["switches"] = switches(run.switches)
    out["switch_count"] = len(run.switches)
    out["recoveries"] = recoveries(t, e_p, run.switches)
    out["status_counts"] = count(R["status"])
    c = load_robot(cfg.robot).chain(chain)
    if len(t):
        m = limit_margin(R["theta"], c.lower, c.upper).min(axis=0)
        out["joint_limit_margin_fraction"] = {n: r12(v) for n, v in
                                              zip(c.joint_names, m, strict=True)}
    else:
        put(out, "joint_limit_margin_fraction", None, NO_CYCLES)
    tol = float(run.task.get("tolerance", WAYPOINT_TOL)) if run.task["type"] == "waypoints" \
        else WAYPOINT_TOL
    err = stall_error(k_p=cfg.controller.k_p, v_max=cfg.controller.v_max, tolerance=tol)
    out["local_minimum_error_m"] = r12(err)
    out["local_minima"] = (local_minima(t, R["p"], R["p_d"],
                                        _nearest(R["p"], run.obstacle_points), run.dt, err)
                           if len(t) else [])
    out["local_minimum_count"] = len(out["local_minima"])
    out["plant_scaled_cycles"] = run.plant_scaled
    if run.task["type"] == "waypoints":
        out["waypoints"] = waypoints(run.waypoints, run.n_waypoints)
    else:
        put(out, "waypoints", None, f"the task is {run.task['type']}, not waypoints")
    out["task_completed"] = task_completed(task_type=run.task["type"], e_p=e_p,
                                           reached=len(run.waypoints), count=run.n_waypoints,
                                           stopped=run.stop)
    step = max(1, round(1.0 / (SERIES_HZ * run.dt)))
    eta_min = np.min(eta, axis=1) if eta.size else np.full(len(t), np.nan)
    clear_min = (np.min(eta - run.segment_radii[None, :], axis=1) if eta.size
                 else np.full(len(t), np.nan))
    out["series"] = {
        "rate_hz": SERIES_HZ, "t_s": series(t, step), "position_error_m": series(e_p, step),
        "orientation_error_rad": series(e_o, step) if pose else [],
        "min_link_eta_m": series(eta_min, step), "min_link_clearance_m": series(clear_min, step),
        "ee_obstacle_distance_m": series(R["d_ee"], step),
        "true_t_s": series(run.truth_t, 1), "true_min_robot_obstacle_distance_m": [],
        "true_min_chain_obstacle_distance_m": series(run.truth_min, 1)}
    return out


def compare(with_avoidance: dict[str, Any], without: dict[str, Any]) -> dict[str, Any] | None:
    """The comparison section of two runs (:func:`metrics_common.comparison`)."""
    return comparison({"avoidance": with_avoidance, "no_avoidance": without})
