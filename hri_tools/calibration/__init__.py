"""Remote calibration of the camera (§4.1): target detection, camera-frame positions,
the solvers (Newton (4.9), closed form, robust), covariance, the extrinsics file, and
observations from calibration logs compared with their ground truth.

The names below are imported on first use (PEP 562, see :func:`hri_tools.lazy_exports`).
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "kabsch": "closed_form",
    "solve_closed_form": "closed_form",
    "PoseSigma": "covariance",
    "pose_covariance": "covariance",
    "sigmas": "covariance",
    "AreaReference": "depth_models",
    "DepthFix": "depth_models",
    "depth_from_area": "depth_models",
    "reference_from_radius": "depth_models",
    "sphere_image": "depth_models",
    "target_from_area": "depth_models",
    "target_from_area_exact": "depth_models",
    "target_from_depth": "depth_models",
    "REASONS": "detection",
    "Detection": "detection",
    "DetectorParams": "detection",
    "detect_target": "detection",
    "rejection_counts": "detection",
    "CalibrationError": "errors",
    "DegenerateGeometryError": "errors",
    "DetectionError": "errors",
    "ExtrinsicsError": "errors",
    "ObservationError": "errors",
    "TruthError": "evaluation",
    "compare": "evaluation",
    "truth_error": "evaluation",
    "Extrinsics": "extrinsics",
    "from_solution": "extrinsics",
    "load_extrinsics": "extrinsics",
    "save_extrinsics": "extrinsics",
    "t_cd_from_offset": "extrinsics",
    "LogObservations": "log_source",
    "LogOptions": "log_source",
    "Truth": "log_source",
    "observations_from_log": "log_source",
    "solve_newton": "newton",
    "NoiseModel": "noise",
    "Observations": "observations",
    "load_observations": "observations",
    "ProtocolResult": "protocol",
    "run_protocol": "protocol",
    "RobustOptions": "robust",
    "solve_robust": "robust",
    "Solution": "solution",
    "SOLVER_NAMES": "solvers",
    "pose_error": "solvers",
    "solve": "solvers",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
