"""Which topics of a log hold the depth image, its camera_info, the joint states and RGB.

The defaults are the hri log format's names (``/camera/depth/image_raw`` ...); a
camera_info left empty is the image topic's ``camera_info`` sibling
(``/camera/depth/image_rect_raw`` → ``/camera/depth/camera_info``), as the ROS
drivers publish it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from hri_tools.frames.errors import FramesError
from hri_tools.logs import schemas as sch

if TYPE_CHECKING:
    from hri_tools.logs import LogReader

# The hri log format's depth names (hri_tools.logs.schemas), for filtering, which must
# not import the log format (it writes its output log with them); calibration and
# replay read hri_tools.logs directly.
DEPTH_TOPIC = sch.DEPTH_TOPIC
DEPTH_FRAME = sch.DEPTH_FRAME
camera_info_topic = sch.camera_info_topic


@dataclass(frozen=True)
class Topics:
    """The topics frames come from.

    ``depth_scale``: metres per unit of a 16UC1 depth image (None: the encoding's
    default, 0.001 = millimetres); ``depth_info`` / ``rgb_info`` "": the image
    topic's ``camera_info`` sibling.
    """

    depth: str = sch.DEPTH_TOPIC
    depth_info: str = ""
    joints: str = sch.JOINT_STATES_TOPIC
    rgb: str = sch.RGB_TOPIC
    rgb_info: str = ""
    depth_scale: float | None = None

    @property
    def depth_camera_info(self) -> str:
        """The depth image's CameraInfo topic."""
        return self.depth_info or sch.camera_info_topic(self.depth)

    @property
    def rgb_camera_info(self) -> str:
        """The RGB image's CameraInfo topic."""
        return self.rgb_info or sch.camera_info_topic(self.rgb)

    def overridden(self, **values: Any) -> Topics:
        """These topics with the given fields replaced (a None value keeps the field):
        command-line options over the configuration."""
        return replace(self, **{k: v for k, v in values.items() if v is not None})


def topics_from_config(section: Any) -> Topics:
    """Topics from the configuration's ``topics:`` section (depth_scale 0 = default)."""
    scale = float(section.depth_scale)
    return Topics(section.depth, section.depth_info, section.joints, section.rgb,
                  section.rgb_info, scale if scale > 0 else None)


#: what each topic type is called in an error
_WHAT = {sch.IMAGE: "image", sch.CAMERA_INFO: "camera_info", sch.JOINT_STATE: "joint-state"}


def topics_of_type(reader: LogReader, type_name: str) -> list[str]:
    """The log's topics of message type ``type_name``, sorted."""
    return sorted(t for t, info in reader.topics.items() if info.type == type_name)


def require_topic(reader: LogReader, topic: str, type_name: str, option: str = "") -> None:
    """Check that ``topic`` is in the log with type ``type_name``; else one line naming
    the log and the topic and listing the log's topics of that type."""
    if topic not in reader.topics:
        same = topics_of_type(reader, type_name)
        what = _WHAT.get(type_name, type_name)
        hint = f"; choose one with {option}" if option and same else ""
        raise FramesError(f"{reader.path}: no {topic} in the log (its {what} topics, "
                          f"{type_name}: {', '.join(same) or 'none'}){hint}",
                          path=reader.path, topic=topic)
    reader.topic(topic, type_name)
