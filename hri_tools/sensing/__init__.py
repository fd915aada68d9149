"""Sensing: depth images to point clouds (4.12) and the Kinect noise model.

The names below are imported on first use (PEP 562, see :func:`hri_tools.lazy_exports`).
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "PinholeCamera": "hri_tools.geometry.camera",
    "NO_READING": "cloud",
    "OUT_OF_RANGE": "cloud",
    "VALID": "cloud",
    "VALID_OUTSIDE_ROI": "cloud",
    "Cloud": "cloud",
    "depth_to_cloud": "cloud",
    "depth_to_cloud_reference": "cloud",
    "SensingError": "errors",
    "apply_noise": "noise",
    "axial_sigma": "noise",
    "gate_range": "noise",
    "lateral_jitter": "noise",
    "quantize_depth": "noise",
    "to_millimetres": "noise",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
