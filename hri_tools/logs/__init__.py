"""The hri log format (MCAP, ros2 profile, CDR): writer, reader, checks, conversion."""

from hri_tools.logs import schemas
from hri_tools.logs.errors import (
    ConvertError,
    DoctorFailedError,
    LogError,
    LogFormatError,
    LogTopicError,
    LogWriteError,
    RecordingInterrupted,
)
from hri_tools.logs.frames import DepthFrame
from hri_tools.logs.images import CameraModel
from hri_tools.logs.info import LogInfo, log_info
from hri_tools.logs.interpolate import DEFAULT_TOLERANCE_NS, JointMatch, JointTrajectory
from hri_tools.logs.reader import ImageFrame, LogReader, PointCloud, PoseSeries, TopicInfo
from hri_tools.logs.writer import PARTIAL_SUFFIX, LogWriter, partial_path

__all__ = [
    "DEFAULT_TOLERANCE_NS",
    "PARTIAL_SUFFIX",
    "CameraModel",
    "ConvertError",
    "DepthFrame",
    "DoctorFailedError",
    "ImageFrame",
    "JointMatch",
    "JointTrajectory",
    "LogError",
    "LogFormatError",
    "LogInfo",
    "LogReader",
    "LogTopicError",
    "LogWriteError",
    "LogWriter",
    "PointCloud",
    "PoseSeries",
    "RecordingInterrupted",
    "TopicInfo",
    "log_info",
    "partial_path",
    "schemas",
]
