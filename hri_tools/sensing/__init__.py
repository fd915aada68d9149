"""Sensing: depth images to point clouds (4.12) and the Kinect noise model."""

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.sensing.cloud import (
    NO_READING,
    OUT_OF_RANGE,
    VALID,
    VALID_OUTSIDE_ROI,
    Cloud,
    depth_to_cloud,
    depth_to_cloud_reference,
)
from hri_tools.sensing.errors import SensingError
from hri_tools.sensing.noise import (
    apply_noise,
    axial_sigma,
    gate_range,
    lateral_jitter,
    quantize_depth,
    to_millimetres,
)

__all__ = [
    "NO_READING",
    "OUT_OF_RANGE",
    "VALID",
    "VALID_OUTSIDE_ROI",
    "Cloud",
    "PinholeCamera",
    "SensingError",
    "apply_noise",
    "axial_sigma",
    "depth_to_cloud",
    "depth_to_cloud_reference",
    "gate_range",
    "lateral_jitter",
    "quantize_depth",
    "to_millimetres",
]
