"""Quaternions (Appendix B), transforms, point-segment distance, pinhole and distorted cameras.

The names below are imported on first use (PEP 562, see :func:`hri_tools.lazy_exports`).
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "quaternion": ".",
    "PinholeCamera": "camera",
    "DistortedCamera": "distortion",
    "DistortionError": "distortion",
    "camera_with_distortion": "distortion",
    "fold_radius": "distortion",
    "lens_note": "distortion",
    "lens_summary": "distortion",
    "closest_point_on_segment": "segment",
    "segment_parameter": "segment",
    "axis_angle_to_matrix": "transforms",
    "euler_zyx_to_matrix": "transforms",
    "homogeneous": "transforms",
    "invert": "transforms",
    "matrix_to_euler_zyx": "transforms",
    "rpy_to_matrix": "transforms",
    "skew": "transforms",
    "transform_points": "transforms",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
