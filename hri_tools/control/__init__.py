"""The kinematic controller (method spec §2-4): joint-limit weight, weighted
pseudo-inverse, position/orientation loops, both repulsive fields, Algorithm I,
tasks, safety and per-cycle status codes."""

from hri_tools.control.controller import Controller, ControllerOptions
from hri_tools.control.direction_change import DirectionChange, change_direction, turn_angle
from hri_tools.control.ee_repulsion import EERepulsion, ee_repulsion, repulsion_magnitude
from hri_tools.control.errors import ControlError, ControlInputError, InvalidValueError
from hri_tools.control.joint_limit_weight import (
    JointLimitWeight,
    limit_gradient,
    limit_potential,
    static_weight,
)
from hri_tools.control.law import Terms, control_law
from hri_tools.control.link_repulsion import (
    LinkRepulsion,
    LinkSegments,
    link_potential,
    repulsion_gain,
)
from hri_tools.control.pseudo_inverse import null_space_term, weighted_pseudo_inverse
from hri_tools.control.record import CycleRecord, RecordLayout, stack
from hri_tools.control.safety import (
    first_non_finite,
    manipulability,
    position_scale,
    velocity_scale,
)
from hri_tools.control.status import Status
from hri_tools.control.tasks import (
    Circle,
    Reference,
    Regulation,
    SampledPath,
    Setpoint,
    SwitchEvent,
    TrackingSwitch,
    WaypointEvent,
    Waypoints,
    orientation_error,
    orientation_velocity,
    position_error,
    position_velocity,
)

__all__ = [
    "Circle",
    "ControlError",
    "ControlInputError",
    "Controller",
    "ControllerOptions",
    "CycleRecord",
    "DirectionChange",
    "EERepulsion",
    "InvalidValueError",
    "JointLimitWeight",
    "LinkRepulsion",
    "LinkSegments",
    "RecordLayout",
    "Reference",
    "Regulation",
    "SampledPath",
    "Setpoint",
    "Status",
    "SwitchEvent",
    "Terms",
    "TrackingSwitch",
    "WaypointEvent",
    "Waypoints",
    "change_direction",
    "control_law",
    "ee_repulsion",
    "first_non_finite",
    "limit_gradient",
    "limit_potential",
    "link_potential",
    "manipulability",
    "null_space_term",
    "orientation_error",
    "orientation_velocity",
    "position_error",
    "position_scale",
    "position_velocity",
    "repulsion_gain",
    "repulsion_magnitude",
    "stack",
    "static_weight",
    "turn_angle",
    "velocity_scale",
    "weighted_pseudo_inverse",
]
