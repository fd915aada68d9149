"""What the metrics of ``hri replay`` and ``hri simulate`` share (one schema,
``metrics.schema.json``; docs/metrics.md): strict numbers (``null`` with a
``<key>_null_reason`` beside it, never NaN), error statistics, link distances,
recoveries after a switch, the headline fields with their units, and the
side-by-side comparison of a run with and without avoidance.

Every key carries its unit: ``_m`` metres, ``_s`` seconds, ``_rad`` radians,
``_hz`` hertz, ``_fraction`` a ratio; a key without a unit is a count, a flag,
a name or an object.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: The version of ``metrics.schema.json`` that these functions write.
SCHEMA_VERSION = 1
RECOVERY_TOL = 0.01  # m: tracking counts as resumed once ‖e_p‖ < 1 cm after a switch back
DONE_TOL = 0.01  # m: a regulation or tracking task is done when its final ‖e_p‖ < 1 cm

NO_CYCLES = "no control cycle ran"
NO_OBSTACLE = "no obstacle was seen during the run"
#: ``options.task`` of a simulation: null, with this reason.
NO_TASK_OPTION = "hri simulate has no --task option: the task is the scenario's (see task)"

#: The headline fields of a run, in table order: key → (unit, what it is). The
#: comparison, summary.csv / summary.json and ``hri compare`` use exactly these
#: keys (the run's own key in ``metrics.json``).
HEADLINE: dict[str, tuple[str, str]] = {
    "task_completed": ("", "the task was completed"),
    "position_error_final_m": ("m", "final position error ‖e_p‖"),
    "position_error_max_m": ("m", "largest position error ‖e_p‖"),
    "position_error_rms_m": ("m", "RMS position error ‖e_p‖"),
    "orientation_error_final_rad": ("rad", "final orientation error (rotation angle)"),
    "min_link_eta_m": ("m", "min obstacle distance η to a link's axis"),
    "min_link_clearance_m": ("m", "min link clearance η − radius"),
    "min_ee_obstacle_distance_m": ("m", "min end effector-obstacle distance"),
    "true_min_robot_obstacle_distance_m": ("m", "true min robot-obstacle distance"),
    "true_min_chain_obstacle_distance_m": ("m", "true min chain-obstacle distance"),
    "regulating_s": ("s", "time regulating (§3.4)"),
    "switch_count": ("", "switches tracking ↔ regulation"),
    "local_minimum_count": ("", "local-minimum episodes"),
    "duration_s": ("s", "time run"),
    "cycles": ("", "control cycles"),
}


def r12(x: float) -> float | None:
    """A float for JSON: finite values rounded to 1e-12 (stable text), None otherwise."""
    x = float(x)
    return round(x, 12) if math.isfinite(x) else None


def put(out: dict[str, Any], key: str, value: Any, reason: str) -> None:
    """``out[key] = value``; when ``value`` is None, ``out[key + "_null_reason"] = reason``."""
    out[key] = value
    if value is None:
        out[f"{key}_null_reason"] = reason


def rotation_angle(e_o_norm: Array) -> Array:
    """The rotation angle (rad, [0, π]) between the orientation and its reference:
    2 asin ‖e_o‖, e_o the vector part of e_q = q_d q⁻¹ with e_qs ≥ 0, eq. (3.17)."""
    return 2.0 * np.arcsin(np.clip(e_o_norm, 0.0, 1.0))


def task_completed(*, task_type: str, e_p: Array, reached: int, count: int,
                   stopped: str | None) -> bool:
    """``task_completed``, the same for a replay and a simulation: never when the
    controller ``stopped`` (why, None: it did not); a waypoints task (``task_type``)
    when all ``count`` waypoints were ``reached``; any other (regulation, circle)
    when the final ‖e_p‖ (``e_p`` (T,) m) is below DONE_TOL = 1 cm. With
    DONE_TOL = RECOVERY_TOL the final sample comes after every switch, so a
    completed task has also recovered from every switch back to tracking."""
    if stopped:
        return False
    if task_type == "waypoints":
        return reached == count
    return bool(e_p.size) and float(e_p[-1]) < DONE_TOL


def error_stats(out: dict[str, Any], prefix: str, *, unit: str, values: Array,
                reason: str) -> None:
    """``out[<prefix>_final_<unit>]``, ``_max_``, ``_rms_``: the last, largest and RMS
    finite value of ``values`` (T,), in ``unit``; null with ``reason`` without any."""
    x = values[np.isfinite(values)]
    values = ((float(x[-1]), float(x.max()), float(np.sqrt(np.mean(x * x)))) if x.size
              else (math.nan,) * 3)
    for name, v in zip(("final", "max", "rms"), values, strict=True):
        put(out, f"{prefix}_{name}_{unit}", r12(v), reason)


def link_distances(out: dict[str, Any], *, t: Array, eta: Array, radii: Array,
                   names: tuple[str, ...]) -> None:
    """The nearest approach of an obstacle to the controlled chain's segments:
    ``min_link_eta_m`` (η, m: the distance to a segment's axis, what the fields
    use), ``min_link_clearance_m`` (η − the segment's radius, m), each with its
    instant (s) and segment, and both per segment. ``t`` (T,) s; ``eta`` (T, K) m,
    NaN or inf where no obstacle was seen; ``radii`` (K,) m."""
    eta = np.where(np.isfinite(eta), eta, np.nan) if eta.size else eta
    if not (eta.size and np.isfinite(eta).any()):
        reason = NO_CYCLES if not len(t) else NO_OBSTACLE
        for key in ("min_link_eta", "min_link_clearance"):
            put(out, f"{key}_m", None, reason)
            put(out, f"{key}_t_s", None, reason)
            put(out, f"{key}_segment", None, reason)
        put(out, "link_distance_by_segment", None, reason)
        return
    clear = eta - radii[None, :]
    for key, d in (("min_link_eta", eta), ("min_link_clearance", clear)):
        k, j = np.unravel_index(int(np.nanargmin(d)), d.shape)
        out[f"{key}_m"] = r12(d[k, j])
        out[f"{key}_t_s"] = r12(t[k])
        out[f"{key}_segment"] = names[j]
    by = {}
    for i, n in enumerate(names):
        seen = np.isfinite(eta[:, i]).any()
        by[n] = {"min_eta_m": r12(np.nanmin(eta[:, i])) if seen else None,
                 "min_clearance_m": r12(np.nanmin(clear[:, i])) if seen else None}
    out["link_distance_by_segment"] = by


def min_distance(out: dict[str, Any], key: str, d: Array, reason: str) -> None:
    """``out[key]``: the smallest finite value of ``d`` (m), null with ``reason``."""
    finite = d[np.isfinite(d)] if d.size else d
    put(out, key, r12(finite.min()) if finite.size else None, reason)


def switches(raw: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The §3.4 switches with units in the names: ``t_s``, ``tau_s`` (the reference
    clock), ``regulating`` (to regulation, else back to tracking), ``distance_m``
    (the obstacle distance that triggered it)."""
    return [{"t_s": r12(s["t"]), "tau_s": r12(s["tau"]), "regulating": bool(s["regulating"]),
             "distance_m": r12(s["distance"])} for s in raw]


def recoveries(t: Array, e_p: Array, raw: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """After each switch back to tracking, how long (s) until ‖e_p‖ < RECOVERY_TOL
    (null with a reason when it never did). ``t`` (T,) s, ``e_p`` (T,) m."""
    out: list[dict[str, Any]] = []
    for s in raw:
        if s["regulating"]:
            continue
        after = np.nonzero((t >= s["t"]) & (e_p < RECOVERY_TOL))[0]
        entry: dict[str, Any] = {"t_s": r12(s["t"])}
        put(entry, "recovered_after_s", r12(t[after[0]] - s["t"]) if after.size else None,
            f"‖e_p‖ stayed ≥ {RECOVERY_TOL:g} m until the end of the run")
        out.append(entry)
    return out


def waypoints(raw: list[dict[str, Any]], count: int) -> dict[str, Any]:
    """The waypoints: how many, how many reached, when (s), the time to reach each
    from the previous one (the first from the start, s) and the error at each (m)."""
    times = [float(w["t"]) for w in raw]
    return {"count": int(count), "reached": len(times), "times_s": [r12(x) for x in times],
            "time_to_reach_s": [r12(x) for x in np.diff([0.0, *times])],
            "errors_m": [r12(w["error"]) for w in raw]}


def series(values: Array, step: int) -> list[float | None]:
    """Every ``step``-th value, as strict JSON numbers (null where not finite)."""
    return [r12(x) for x in values[::step]]


def headline(m: dict[str, Any]) -> dict[str, Any]:
    """The :data:`HEADLINE` fields of run metrics ``m`` (with their null reasons)."""
    out: dict[str, Any] = {}
    for key in HEADLINE:
        out[key] = m.get(key)
        if m.get(f"{key}_null_reason") is not None:
            out[f"{key}_null_reason"] = m[f"{key}_null_reason"]
    return out


def comparison(runs: dict[str, dict[str, Any]]) -> dict[str, Any] | None:
    """The run with avoidance beside the one without (``runs``' ``avoidance`` and
    ``no_avoidance``): their headline fields, the difference with − without of
    each number (positive: larger with avoidance; null with a reason when either is
    missing), and per segment the minimum η. None without both runs."""
    a, b = runs.get("avoidance"), runs.get("no_avoidance")
    if a is None or b is None:
        return None
    ha, hb = headline(a), headline(b)
    diff: dict[str, Any] = {}
    for key in HEADLINE:
        va, vb = ha[key], hb[key]
        if isinstance(va, bool) or isinstance(vb, bool):
            continue
        missing = [w for w, v in (("with", va), ("without", vb)) if v is None]
        value = None if missing else (va - vb if isinstance(va, int) and isinstance(vb, int)
                                      else r12(va - vb))
        put(diff, key, value, "not measured in either run" if len(missing) == 2 else
            f"not measured in the run {''.join(missing)} avoidance")
    by_a, by_b = a.get("link_distance_by_segment"), b.get("link_distance_by_segment")
    segments = None
    if by_a is not None and by_b is not None:
        segments = {}
        for n, sa in by_a.items():
            ea, eb = sa["min_eta_m"], by_b[n]["min_eta_m"]
            segments[n] = {"with_avoidance_min_eta_m": ea, "without_avoidance_min_eta_m": eb,
                           "difference_m": (None if ea is None or eb is None
                                            else r12(ea - eb))}
    out = {"with_avoidance_run": "avoidance", "without_avoidance_run": "no_avoidance",
           "with_avoidance": ha, "without_avoidance": hb, "difference": diff}
    put(out, "link_distance_by_segment", segments, "no obstacle was seen in one of the runs")
    return out
