"""Robot removal (§4.3): spheres, cylinders, ellipsoids, reach crop, labels, accuracy,
coverage of the real geometry, filtering logs and comparing the methods.

The names below are imported on first use (PEP 562, see :func:`hri_tools.lazy_exports`).
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "labels": ".",
    "Accuracy": "accuracy",
    "near_robot": "accuracy",
    "robot_left_by_link": "accuracy",
    "score": "accuracy",
    "total": "accuracy",
    "Comparison": "compare",
    "MethodRun": "compare",
    "LinkCoverage": "coverage",
    "needed_radius": "coverage",
    "Cylinders": "cylinders",
    "build_cylinders": "cylinders",
    "Ellipsoids": "ellipsoids",
    "build_ellipsoids": "ellipsoids",
    "FilterError": "errors",
    "FilterLogWriter": "export",
    "color_labels": "export",
    "save_cloud": "export",
    "LogFrame": "logrun",
    "filter_frames": "logrun",
    "FilterResult": "pipeline",
    "RobotFilter": "pipeline",
    "Workspace": "reach",
    "workspace_ball": "reach",
    "label_reference": "reference",
    "owner_segment": "reference",
    "robot_codes": "reference",
    "LinkSegments": "segments",
    "padded_segments": "segments",
    "METHODS": "shapes",
    "ShapeSet": "shapes",
    "build_shapes": "shapes",
    "Spheres": "spheres",
    "build_spheres": "spheres",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
