"""Simulation: the pybullet DIA10 stand-in plant, obstacles and an operator, a
synthetic Kinect, scenarios, and recording them into logs; logs of any URDF robot
(:mod:`~hri_tools.sim.urdf_log`).

The names below are imported on first use (PEP 562, see :func:`hri_tools.lazy_exports`).
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "CommandError": "errors",
    "ScenarioError": "errors",
    "SimError": "errors",
    "Kinect": "kinect",
    "KinectFrame": "kinect",
    "look_at_pose": "kinect",
    "CartesianMotion": "motion",
    "CircleReference": "motion",
    "HoldMotion": "motion",
    "HoldReference": "motion",
    "JointKeyframes": "motion",
    "Motion": "motion",
    "WaypointReference": "motion",
    "PointObstacle": "obstacles",
    "WorldSpec": "obstacles",
    "Operator": "operator",
    "KeyframePath": "paths",
    "OscillatePath": "paths",
    "Path": "paths",
    "StaticPath": "paths",
    "path_from_dict": "paths",
    "MODES": "plant",
    "Distances": "plant",
    "Plant": "plant",
    "ClosedFormStep": "plant_step",
    "StepInfo": "plant_step",
    "limit_command": "plant_kernels",
    "PoseSolution": "poses",
    "aim_configuration": "poses",
    "start_configuration": "poses",
    "RecordResult": "record",
    "parse_resolution": "record",
    "Scenario": "scenarios",
    "list_scenarios": "scenarios",
    "load_scenario": "scenarios",
    "parse_scenario": "scenarios",
    "scenario_names": "scenarios",
    "Scene": "scene",
    "LeastDistances": "truth_query",
    "CameraSpec": "urdf_log",
    "JointTrajectory": "urdf_log",
    "SphereObstacle": "urdf_log",
    "record_urdf_log": "urdf_log",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
