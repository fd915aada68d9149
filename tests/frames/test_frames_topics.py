"""Topics: defaults, the camera_info sibling, the configuration section and its rules,
options over the configuration."""

from __future__ import annotations

import pytest

from hri_tools import config as cfg
from hri_tools.config_rules import ConfigError
from hri_tools.frames import Topics, topics_from_config


def test_defaults_and_the_camera_info_sibling() -> None:
    t = Topics()
    assert (t.depth, t.depth_camera_info, t.joints) == (
        "/camera/depth/image_raw", "/camera/depth/camera_info", "/joint_states")
    rs = t.overridden(depth="/camera/depth/image_rect_raw", joints=None)
    assert rs.depth_camera_info == "/camera/depth/camera_info" and rs.joints == "/joint_states"
    assert Topics(depth_info="/info").depth_camera_info == "/info"
    assert Topics(rgb="/camera/color/image_raw").rgb_camera_info == "/camera/color/camera_info"


def test_configuration_section() -> None:
    c = cfg.from_dict({"topics": {"depth": "/camera/depth/image_rect_raw", "depth_scale": 0.0001}})
    t = topics_from_config(c.topics)
    assert t.depth == "/camera/depth/image_rect_raw" and t.depth_scale == 0.0001
    assert topics_from_config(cfg.Config().topics) == Topics()  # 0 = the encoding's default
    assert topics_from_config(c.topics).overridden(depth_scale=0.001).depth_scale == 0.001


@pytest.mark.parametrize(("topics", "key"), [
    ({"depth": "camera/depth"}, "topics.depth"),
    ({"joints": "/joint states"}, "topics.joints"),
    ({"depth_scale": -0.001}, "topics.depth_scale"),
    ({"rgb": "/camera/depth/image_raw"}, "topics.rgb"),
    ({"rgb_info": "/camera/rgb/image_raw"}, "topics.rgb_info"),
    ({"nope": "/x"}, "topics.nope"),
])
def test_configuration_refuses(topics: dict, key: str) -> None:
    with pytest.raises(ConfigError) as exc:
        cfg.from_dict({"topics": topics})
    assert exc.value.key == key and key in str(exc.value)
