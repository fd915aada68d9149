"""The topic options of ``hri filter``, ``hri replay`` and ``hri calibrate``: where the
depth image, its camera_info and the joint states are in the log, and for calibration
the RGB image and its camera_info (over the configuration's ``topics:`` section)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import click

Command = Callable[..., Any]

_OPTIONS = (
    click.option("--depth-topic", default=None,
                 help="Depth image topic (default: topics.depth, /camera/depth/image_raw)."),
    click.option("--camera-info-topic", default=None,
                 help="The depth image's CameraInfo topic (default: topics.depth_info, "
                      "else the depth topic's camera_info sibling)."),
    click.option("--joints-topic", default=None,
                 help="JointState topic (default: topics.joints, /joint_states)."),
    click.option("--depth-scale", type=click.FloatRange(min=0.0, min_open=True, max=1.0),
                 default=None,
                 help="Metres per unit of a 16UC1 depth image (default: topics.depth_scale, "
                      "else 0.001: millimetres)."),
)

_RGB_OPTIONS = (
    click.option("--rgb-topic", default=None,
                 help="RGB image topic (default: topics.rgb, /camera/rgb/image_raw)."),
    click.option("--rgb-info-topic", default=None,
                 help="The RGB image's CameraInfo topic (default: topics.rgb_info, else the "
                      "RGB topic's camera_info sibling)."),
)

#: option name → :class:`hri_tools.frames.Topics` field
_FIELDS = {"depth_topic": "depth", "camera_info_topic": "depth_info",
           "joints_topic": "joints", "depth_scale": "depth_scale", "rgb_topic": "rgb",
           "rgb_info_topic": "rgb_info"}


def _decorate(f: Command, rgb: bool) -> Command:
    @functools.wraps(f)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        topics = {field: kwargs.pop(name) for name, field in _FIELDS.items() if name in kwargs}
        return f(*args, topics=topics, **kwargs)

    for option in reversed((*_OPTIONS, *(_RGB_OPTIONS if rgb else ()))):
        wrapper = option(wrapper)
    return wrapper


def topic_options(f: Command | None = None, *, rgb: bool = False) -> Any:
    """Add the topic options (``rgb``: also ``--rgb-topic`` and ``--rgb-info-topic``, for
    ``hri calibrate``: the other commands read no RGB); the command receives them as one
    ``topics`` dict of :class:`hri_tools.frames.Topics` fields (None: not given). Used
    bare (``@topic_options``) or called (``@topic_options(rgb=True)``)."""
    if f is not None:
        return _decorate(f, rgb)
    return lambda g: _decorate(g, rgb)
