"""Plain dictionaries (JSON-able) of a calibration result, of what a log gave, and of
the comparison with the truth: what ``hri calibrate --json`` prints."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.calibration.covariance import sigmas
from hri_tools.calibration.evaluation import TruthError
from hri_tools.calibration.extrinsics import Extrinsics
from hri_tools.calibration.log_source import LogObservations
from hri_tools.calibration.observations import Observations
from hri_tools.calibration.solution import Solution
from hri_tools.geometry.transforms import matrix_to_euler_zyx

Array = NDArray[np.float64]


def pose_dict(T: Array) -> dict[str, Any]:
    """Translation (m), Euler ZYX angles (rad) and the 4×4 matrix of a pose."""
    return {"translation": T[:3, 3], "euler_zyx": matrix_to_euler_zyx(T[:3, :3]), "matrix": T}


def result_dict(sol: Solution, ext: Extrinsics, obs: Observations) -> dict[str, Any]:
    """The estimate T_bc, T_bd with 1σ, status, and residuals (4.6) per observation (mm)."""
    d: dict[str, Any] = {
        "solver": sol.solver, "converged": sol.converged, "iterations": sol.iterations,
        "message": sol.message, "n_observations": len(obs),
        "n_inliers": int(sol.inliers.sum()),
        "rejected": [obs.labels[i] for i in np.nonzero(~sol.inliers)[0]],
        "rms_mm": sol.rms_mm,
        "T_bc": pose_dict(ext.T_bc), "T_bd": pose_dict(ext.T_bd),
        "residuals_mm": [{"label": obs.labels[i], "f": 1000.0 * sol.residuals[i],
                          "norm": float(1000.0 * np.linalg.norm(sol.residuals[i])),
                          "inlier": bool(sol.inliers[i])} for i in range(len(obs))],
    }
    if sol.covariance is not None:
        for key, cov in (("T_bc", sol.covariance), ("T_bd", ext.covariance_bd)):
            s = sigmas(cov)
            d[key]["sigma_position_mm"] = s.position_mm
            d[key]["sigma_rotation_deg"] = s.rotation_deg
    return d


def log_dict(lo: LogObservations) -> dict[str, Any]:
    """Where the observations came from: topic, frames, rejections per reason, the
    depth source, cameras, T_cd and ground truth sources, warnings."""
    cam = lo.rgb_camera
    return {
        "path": lo.observations.source, "kind": lo.kind, "topic": lo.topic,
        "frames": lo.frames, "usable": lo.usable, "rejected": lo.rejections,
        "depth_from": lo.depth_from,
        "area_model": lo.area_model if lo.depth_from == "area" else None,
        "rgb_camera": {"width": cam.width, "height": cam.height, "fx": cam.fx, "fy": cam.fy,
                       "cx": cam.cx, "cy": cam.cy, "source": lo.rgb_camera_source},
        "T_cd": {"matrix": lo.T_cd, "source": lo.t_cd_source},
        "ground_truth": None if lo.truth is None else {
            "source": lo.truth.source, "T_bc": pose_dict(lo.truth.T_bc),
            "spread_mm": lo.truth.spread_mm},
        "warnings": list(lo.warnings),
    }


def truth_dict(chosen: TruthError, rows: list[TruthError]) -> dict[str, Any]:
    """Errors of the chosen estimate and every row of the comparison."""
    return {"position_error_mm": chosen.position_mm, "rotation_error_deg": chosen.rotation_deg,
            "position_error_bd_mm": chosen.position_bd_mm,
            "comparison": [r.to_dict() for r in rows]}
