"""The frozen message definitions equal what rosbags' typestore generates (rosbag2's format)."""

from __future__ import annotations

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from hri_tools.logs import schemas as sch

ROS_TYPES = [t for t in sch.SCHEMAS if not t.startswith("hri_msgs/")]


@pytest.mark.parametrize("store", [Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY])
@pytest.mark.parametrize("type_name", ROS_TYPES)
def test_ros_definitions_equal_the_typestore(store: Stores, type_name: str) -> None:
    text, _ = get_typestore(store).generate_msgdef(type_name, ros_version=2)
    assert sch.SCHEMAS[type_name] == text


def test_every_log_type_has_a_definition() -> None:
    assert set(ROS_TYPES) == {sch.IMAGE, sch.CAMERA_INFO, sch.JOINT_STATE, sch.TF_MESSAGE,
                              sch.POSE_STAMPED, sch.POSE_ARRAY, sch.POINT_CLOUD2, sch.STRING}


def test_target_observation_definition_is_what_the_typestore_generates() -> None:
    """The project's own type: parsed by rosbags, then regenerated to the same text."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    text = sch.SCHEMAS[sch.TARGET_OBSERVATION]
    own = text.split("=" * 80 + "\n")[0]
    ts.register(get_types_from_msg(own, sch.TARGET_OBSERVATION))
    generated, _ = ts.generate_msgdef(sch.TARGET_OBSERVATION, ros_version=2)
    strip = "\n".join(line for line in text.splitlines() if not line.startswith("#")) + "\n"
    assert generated == strip
