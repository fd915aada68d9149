"""Robot removal (§4.3): spheres, cylinders, ellipsoids, reach crop, labels, accuracy,
coverage of the real geometry, filtering logs and comparing the methods."""

from hri_tools.filtering import labels
from hri_tools.filtering.accuracy import Accuracy, near_robot, robot_left_by_link, score, total
from hri_tools.filtering.compare import Comparison, MethodRun, compare
from hri_tools.filtering.coverage import LinkCoverage, coverage, needed_radius
from hri_tools.filtering.cylinders import Cylinders, build_cylinders
from hri_tools.filtering.ellipsoids import Ellipsoids, build_ellipsoids
from hri_tools.filtering.errors import FilterError
from hri_tools.filtering.export import FilterLogWriter, color_labels, save_cloud
from hri_tools.filtering.logrun import (
    Extrinsics,
    LogFrame,
    filter_frames,
    log_extrinsics,
    log_frames,
)
from hri_tools.filtering.pipeline import FilterResult, RobotFilter
from hri_tools.filtering.reach import Workspace, workspace_ball
from hri_tools.filtering.reference import label_reference, owner_segment, robot_codes
from hri_tools.filtering.segments import LinkSegments, padded_segments
from hri_tools.filtering.shapes import METHODS, ShapeSet, build_shapes
from hri_tools.filtering.spheres import Spheres, build_spheres

__all__ = [
    "METHODS",
    "Accuracy",
    "Comparison",
    "Cylinders",
    "Ellipsoids",
    "Extrinsics",
    "FilterError",
    "FilterLogWriter",
    "FilterResult",
    "LinkCoverage",
    "LinkSegments",
    "LogFrame",
    "MethodRun",
    "RobotFilter",
    "ShapeSet",
    "Spheres",
    "Workspace",
    "build_cylinders",
    "build_ellipsoids",
    "build_shapes",
    "build_spheres",
    "color_labels",
    "compare",
    "coverage",
    "filter_frames",
    "label_reference",
    "labels",
    "log_extrinsics",
    "log_frames",
    "near_robot",
    "needed_radius",
    "owner_segment",
    "padded_segments",
    "robot_codes",
    "robot_left_by_link",
    "save_cloud",
    "score",
    "total",
    "workspace_ball",
]
