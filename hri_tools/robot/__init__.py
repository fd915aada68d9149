"""Robot model: URDF loading, chains, FK, point Jacobians, limits, segments."""

from hri_tools.robot.chain import Chain, ChainLink
from hri_tools.robot.errors import RobotError
from hri_tools.robot.ik import IKResult, solve_ik
from hri_tools.robot.limits import LimitViolation, limit_margin, violations, within_limits
from hri_tools.robot.model import RobotModel, Segments, load_robot
from hri_tools.robot.stand_in import URDF_PATH, build_urdf, joint_names
from hri_tools.robot.urdf import Joint, RobotDescription, load_urdf, parse_urdf

__all__ = [
    "URDF_PATH",
    "Chain",
    "ChainLink",
    "IKResult",
    "Joint",
    "LimitViolation",
    "RobotDescription",
    "RobotError",
    "RobotModel",
    "Segments",
    "build_urdf",
    "joint_names",
    "limit_margin",
    "load_robot",
    "load_urdf",
    "parse_urdf",
    "solve_ik",
    "violations",
    "within_limits",
]
