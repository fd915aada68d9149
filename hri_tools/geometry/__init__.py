"""Quaternions (Appendix B), transforms, and point-segment distance."""

from hri_tools.geometry import quaternion
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.segment import closest_point_on_segment, segment_parameter
from hri_tools.geometry.transforms import (
    axis_angle_to_matrix,
    euler_zyx_to_matrix,
    homogeneous,
    invert,
    matrix_to_euler_zyx,
    rpy_to_matrix,
    skew,
    transform_points,
)

__all__ = [
    "PinholeCamera",
    "axis_angle_to_matrix",
    "closest_point_on_segment",
    "euler_zyx_to_matrix",
    "homogeneous",
    "invert",
    "matrix_to_euler_zyx",
    "quaternion",
    "rpy_to_matrix",
    "segment_parameter",
    "skew",
    "transform_points",
]
