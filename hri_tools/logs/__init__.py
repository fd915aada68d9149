"""The hri log format (MCAP, ros2 profile, CDR): writer, reader, checks, conversion.

The names below are imported on first use (PEP 562, see :func:`hri_tools.lazy_exports`),
so that importing the package loads neither ``mcap`` nor numba.
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "schemas": ".",
    "ConvertError": "errors",
    "DoctorFailedError": "errors",
    "LogError": "errors",
    "LogFormatError": "errors",
    "LogTopicError": "errors",
    "LogValueError": "errors",
    "LogWriteError": "errors",
    "RecordingInterrupted": "errors",
    "DepthFrame": "frames",
    "CameraModel": "images",
    "LogInfo": "info",
    "log_info": "info",
    "DEFAULT_TOLERANCE_NS": "interpolate",
    "JointMatch": "interpolate",
    "JointTrajectory": "interpolate",
    "ImageFrame": "reader",
    "LogReader": "reader",
    "PointCloud": "reader",
    "PoseSeries": "reader",
    "TopicInfo": "reader",
    "PARTIAL_SUFFIX": "writer",
    "LogWriter": "writer",
    "partial_path": "writer",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
