"""Remote calibration of the camera (§4.1): target detection, camera-frame positions,
the solvers (Newton (4.9), closed form, robust), covariance, the extrinsics file, and
observations from calibration logs compared with their ground truth."""

from hri_tools.calibration.closed_form import kabsch, solve_closed_form
from hri_tools.calibration.covariance import PoseSigma, pose_covariance, sigmas
from hri_tools.calibration.depth_models import (
    AreaReference,
    DepthFix,
    depth_from_area,
    reference_from_radius,
    sphere_image,
    target_from_area,
    target_from_area_exact,
    target_from_depth,
)
from hri_tools.calibration.detection import (
    REASONS,
    Detection,
    DetectorParams,
    detect_target,
    rejection_counts,
)
from hri_tools.calibration.errors import (
    CalibrationError,
    DegenerateGeometryError,
    DetectionError,
    ExtrinsicsError,
    ObservationError,
)
from hri_tools.calibration.evaluation import TruthError, compare, truth_error
from hri_tools.calibration.extrinsics import (
    Extrinsics,
    from_solution,
    load_extrinsics,
    save_extrinsics,
    t_cd_from_offset,
)
from hri_tools.calibration.log_source import (
    LogObservations,
    LogOptions,
    Truth,
    observations_from_log,
)
from hri_tools.calibration.newton import solve_newton
from hri_tools.calibration.noise import NoiseModel
from hri_tools.calibration.observations import Observations, load_observations
from hri_tools.calibration.protocol import ProtocolResult, run_protocol
from hri_tools.calibration.robust import RobustOptions, solve_robust
from hri_tools.calibration.solution import Solution
from hri_tools.calibration.solvers import SOLVER_NAMES, pose_error, solve

__all__ = [
    "REASONS",
    "SOLVER_NAMES",
    "AreaReference",
    "CalibrationError",
    "DegenerateGeometryError",
    "DepthFix",
    "Detection",
    "DetectionError",
    "DetectorParams",
    "Extrinsics",
    "ExtrinsicsError",
    "LogObservations",
    "LogOptions",
    "NoiseModel",
    "ObservationError",
    "Observations",
    "PoseSigma",
    "ProtocolResult",
    "RobustOptions",
    "Solution",
    "Truth",
    "TruthError",
    "compare",
    "depth_from_area",
    "detect_target",
    "from_solution",
    "kabsch",
    "load_extrinsics",
    "load_observations",
    "observations_from_log",
    "pose_covariance",
    "pose_error",
    "reference_from_radius",
    "rejection_counts",
    "run_protocol",
    "save_extrinsics",
    "sigmas",
    "solve",
    "solve_closed_form",
    "solve_newton",
    "solve_robust",
    "sphere_image",
    "t_cd_from_offset",
    "target_from_area",
    "target_from_area_exact",
    "target_from_depth",
    "truth_error",
]
