"""Task references and the position/orientation loops."""

from hri_tools.control.tasks.base import Reference, Setpoint
from hri_tools.control.tasks.circle import Circle
from hri_tools.control.tasks.obstacle_switch import SwitchEvent, TrackingSwitch
from hri_tools.control.tasks.orientation import orientation_error, orientation_velocity
from hri_tools.control.tasks.position import position_error, position_velocity
from hri_tools.control.tasks.regulation import Regulation
from hri_tools.control.tasks.sampled_path import SampledPath
from hri_tools.control.tasks.waypoints import WaypointEvent, Waypoints

__all__ = [
    "Circle",
    "Reference",
    "Regulation",
    "SampledPath",
    "Setpoint",
    "SwitchEvent",
    "TrackingSwitch",
    "WaypointEvent",
    "Waypoints",
    "orientation_error",
    "orientation_velocity",
    "position_error",
    "position_velocity",
]
