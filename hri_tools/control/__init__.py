"""The kinematic controller (method spec §2-4): joint-limit weight, weighted
pseudo-inverse, position/orientation loops, both repulsive fields, Algorithm I,
tasks, safety and per-cycle status codes.

The names below are imported on first use (PEP 562, see :func:`hri_tools.lazy_exports`).
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "Controller": "controller",
    "ControllerOptions": "controller",
    "DirectionChange": "direction_change",
    "change_direction": "direction_change",
    "turn_angle": "direction_change",
    "EERepulsion": "ee_repulsion",
    "repulsion_magnitude": "ee_repulsion",
    "ControlError": "errors",
    "ControlInputError": "errors",
    "InvalidValueError": "errors",
    "JointLimitWeight": "joint_limit_weight",
    "limit_gradient": "joint_limit_weight",
    "limit_potential": "joint_limit_weight",
    "static_weight": "joint_limit_weight",
    "Terms": "law",
    "control_law": "law",
    "LinkRepulsion": "link_repulsion",
    "LinkSegments": "link_repulsion",
    "link_potential": "link_repulsion",
    "repulsion_gain": "link_repulsion",
    "null_space_term": "pseudo_inverse",
    "weighted_pseudo_inverse": "pseudo_inverse",
    "CycleRecord": "record",
    "RecordLayout": "record",
    "stack": "record",
    "first_non_finite": "safety",
    "manipulability": "safety",
    "position_scale": "safety",
    "velocity_scale": "safety",
    "Status": "status",
    "Circle": "tasks",
    "Reference": "tasks",
    "Regulation": "tasks",
    "SampledPath": "tasks",
    "Setpoint": "tasks",
    "SwitchEvent": "tasks",
    "TrackingSwitch": "tasks",
    "WaypointEvent": "tasks",
    "Waypoints": "tasks",
    "orientation_error": "tasks",
    "orientation_velocity": "tasks",
    "position_error": "tasks",
    "position_velocity": "tasks",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
