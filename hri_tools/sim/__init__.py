"""Simulation: the pybullet DIA10 stand-in plant, obstacles and an operator, a
synthetic Kinect, scenarios, and recording them into logs."""

from hri_tools.sim.errors import CommandError, ScenarioError, SimError
from hri_tools.sim.kinect import Kinect, KinectFrame, look_at_pose
from hri_tools.sim.motion import (
    CartesianMotion,
    CircleReference,
    HoldMotion,
    HoldReference,
    JointKeyframes,
    Motion,
    WaypointReference,
)
from hri_tools.sim.obstacles import PointObstacle, WorldSpec
from hri_tools.sim.operator import Operator
from hri_tools.sim.paths import KeyframePath, OscillatePath, Path, StaticPath, path_from_dict
from hri_tools.sim.plant import MODES, Distances, Plant, StepInfo
from hri_tools.sim.plant_kernels import limit_command
from hri_tools.sim.poses import PoseSolution, aim_configuration, start_configuration
from hri_tools.sim.record import RecordResult, parse_resolution, record
from hri_tools.sim.scenarios import (
    Scenario,
    list_scenarios,
    load_scenario,
    parse_scenario,
    scenario_names,
)
from hri_tools.sim.scene import Scene

__all__ = [
    "MODES",
    "CartesianMotion",
    "CircleReference",
    "CommandError",
    "Distances",
    "HoldMotion",
    "HoldReference",
    "JointKeyframes",
    "KeyframePath",
    "Kinect",
    "KinectFrame",
    "Motion",
    "Operator",
    "OscillatePath",
    "Path",
    "Plant",
    "PointObstacle",
    "PoseSolution",
    "RecordResult",
    "Scenario",
    "ScenarioError",
    "Scene",
    "SimError",
    "StaticPath",
    "StepInfo",
    "WaypointReference",
    "WorldSpec",
    "aim_configuration",
    "limit_command",
    "list_scenarios",
    "load_scenario",
    "look_at_pose",
    "parse_resolution",
    "parse_scenario",
    "path_from_dict",
    "record",
    "scenario_names",
    "start_configuration",
]
