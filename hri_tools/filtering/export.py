"""Filter output: an MCAP log Foxglove can show, or one frame as PLY/PCD (open3d).

The output log holds, per filtered frame: the depth image and its CameraInfo, the
label image (``/filter/labels``, 16UC1, codes of :mod:`labels`) and a colour version
of it (``/filter/labels_color``, rgb8), the kept obstacle points
(``/filter/obstacles``) and the removed robot points with their link code
(``/filter/robot``, field ``link``), both ``sensor_msgs/msg/PointCloud2`` in the
robot's root frame; with the robot model: ``/robot_description`` (the URDF, latched,
once), its fixed joints on ``/tf_static`` (once), ``/joint_states`` (the frame's
joint state) and one ``/tf`` message per frame with the movable joints (each URDF
link under its URDF parent) and the transform root → depth optical frame used. The
names are the hri log format's (:mod:`hri_tools.frames.topics`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.atomic import atomic_path
from hri_tools.filtering import labels as lab
from hri_tools.filtering.errors import FilterError
from hri_tools.filtering.logrun import LogFrame
from hri_tools.frames.topics import DEPTH_FRAME, DEPTH_TOPIC, camera_info_topic
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.robot import RobotModel

DEPTH_INFO_TOPIC = camera_info_topic(DEPTH_TOPIC)

LABELS_TOPIC = "/filter/labels"
LABELS_COLOR_TOPIC = "/filter/labels_color"
OBSTACLES_TOPIC = "/filter/obstacles"
ROBOT_TOPIC = "/filter/robot"

#: colours (rgb8) per class of :data:`labels.CLASS_NAMES`
CLASS_COLORS = np.array([[0, 0, 0],  # no reading
                         [40, 90, 220],  # robot
                         [255, 140, 0],  # kept obstacle
                         [110, 110, 110],  # out of reach
                         [60, 0, 60]], dtype=np.uint8)  # out of range
CLOUD_SUFFIXES = (".ply", ".pcd")


def color_labels(labels: lab.Labels) -> NDArray[np.uint8]:
    """rgb8 image (H, W, 3) of a label image, one colour per class."""
    return CLASS_COLORS[lab.classify(labels)]


class FilterLogWriter:
    """Writes filtered frames to an MCAP log (context manager) through ``writer``, an
    open :class:`hri_tools.logs.LogWriter` (filtering does not import the log format;
    the caller opens it, with its signal handling)."""

    def __init__(self, writer: Any, camera: PinholeCamera, *, model: RobotModel) -> None:
        self.camera = camera
        self.frame_id = DEPTH_FRAME
        self.model = model
        #: the frame of the clouds and the camera's parent: the robot's root link
        self.base = model.root
        self._w = writer
        self._described = False

    def __enter__(self) -> FilterLogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self._w.__exit__(*exc)  # type: ignore[arg-type]

    def write(self, fr: LogFrame) -> None:
        """One filtered frame (skipped frames are not written)."""
        res = fr.result
        if res is None or fr.T_bd is None:
            return
        t, lt = fr.stamp_ns, fr.log_time_ns
        w = self._w
        depth = np.ascontiguousarray(fr.depth)
        if depth.dtype == np.uint16:
            w.write_depth(t, depth, self.frame_id, log_time_ns=lt)
        else:  # float32 metres (another 16UC1 scale, or 32FC1), written as it was read
            w.write_image(DEPTH_TOPIC, t, self.frame_id, depth.astype(np.float32), "32FC1", lt)
        w.write_camera_info(t, self.camera, self.frame_id, DEPTH_INFO_TOPIC, lt)
        camera_edge = (self.base, self.frame_id, fr.T_bd)
        if fr.q is not None:
            if not self._described:  # the URDF and the fixed joints, once (latched)
                w.write_robot(t, self.model, log_time_ns=lt)
                self._described = True
            w.write_robot_state(t, self.model, fr.q, extra=[camera_edge], log_time_ns=lt)
        else:
            w.write_tf(t, [camera_edge], log_time_ns=lt)
        w.write_image(LABELS_TOPIC, t, self.frame_id, res.labels, "16UC1", lt)
        w.write_image(LABELS_COLOR_TOPIC, t, self.frame_id, color_labels(res.labels), "rgb8", lt)
        w.write_pointcloud(OBSTACLES_TOPIC, t, self.base, res.kept_points(), lt)
        robot = res.robot_mask
        w.write_pointcloud(ROBOT_TOPIC, t, self.base, res.cloud.points[robot], lt,
                           fields={"link": res.labels[robot].astype(np.float32)})

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """An extra metadata record (e.g. the run's counts)."""
        self._w.add_metadata(name, data)


def save_cloud(path: str | Path, fr: LogFrame) -> Path:
    """Every valid point of one filtered frame as PLY or PCD (by suffix), coloured by
    class (:data:`CLASS_COLORS`), written atomically through open3d."""
    import open3d as o3d

    target = Path(path)
    if target.suffix.lower() not in CLOUD_SUFFIXES:
        raise FilterError(f"{target}: point cloud output must end in .ply or .pcd")
    res = fr.result
    if res is None:
        raise FilterError(f"{target}: frame {fr.index} was not filtered ({fr.skipped})")
    valid = lab.valid_mask(res.labels)
    pcd = o3d.geometry.PointCloud()
    pcd.points = o3d.utility.Vector3dVector(res.cloud.points[valid])
    colors = CLASS_COLORS[lab.classify(res.labels)[valid]].astype(float) / 255.0
    pcd.colors = o3d.utility.Vector3dVector(colors)
    with atomic_path(target, suffix=target.suffix) as tmp:
        if not o3d.io.write_point_cloud(str(tmp), pcd, write_ascii=False):
            raise FilterError(f"{target}: open3d could not write the point cloud")
    return target
