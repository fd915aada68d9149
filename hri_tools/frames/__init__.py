"""From a log to frames: topics, joint order and interpolation, the camera pose by TF
composition (``/tf_static`` + ``/tf``, robot links by FK), extrinsics sources.

Between :mod:`hri_tools.logs` / :mod:`hri_tools.robot` below and filtering,
calibration and replay above. The names below are imported on first use (PEP 562,
see :func:`hri_tools.lazy_exports`).
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "FramesError": "errors",
    "Extrinsics": "extrinsics",
    "file_extrinsics": "extrinsics",
    "log_extrinsics": "extrinsics",
    "JointState": "joints",
    "check_joint_values": "joints",
    "columns": "joints",
    "joint_order": "joints",
    "joint_span": "joints",
    "state_at": "joints",
    "Frame": "source",
    "FrameSource": "source",
    "log_frames": "source",
    "Chain": "tf_tree",
    "EdgeSeries": "tf_tree",
    "TfTree": "tf_tree",
    "slerp": "tf_tree",
    "Topics": "topics",
    "require_topic": "topics",
    "topics_from_config": "topics",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
