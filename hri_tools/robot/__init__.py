"""Robot model: URDF loading, chains, FK, point Jacobians, limits, segments.

The names below are imported on first use (PEP 562, see :func:`hri_tools.lazy_exports`).
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "Chain": "chain",
    "ChainLink": "chain",
    "RobotError": "errors",
    "IKResult": "ik",
    "solve_ik": "ik",
    "LimitViolation": "limits",
    "limit_margin": "limits",
    "violations": "limits",
    "within_limits": "limits",
    "RobotModel": "model",
    "Segments": "model",
    "load_robot": "model",
    "URDF_PATH": "stand_in",
    "build_urdf": "stand_in",
    "joint_names": "stand_in",
    "Joint": "urdf",
    "RobotDescription": "urdf",
    "load_urdf": "urdf",
    "parse_urdf": "urdf",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
