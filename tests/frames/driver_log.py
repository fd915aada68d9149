"""Logs as ROS drivers write them, by the official ``mcap`` writer with ``mcap_ros2``
(message definitions from rosbags' typestore): not by our LogWriter."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap_ros2.writer import Writer
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

#: realsense2_camera's camera_depth_frame → camera_depth_optical_frame rotation (x, y, z, w)
OPTICAL_QUAT = (-0.5, 0.5, -0.5, 0.5)


def optical_rotation() -> np.ndarray:
    """The driver's optical rotation as a 4×4 pose."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(OPTICAL_QUAT).as_matrix()
    return T


def _stamp(t_ns: int) -> dict:
    return {"sec": int(t_ns // 1_000_000_000), "nanosec": int(t_ns % 1_000_000_000)}


def _header(t_ns: int, frame_id: str) -> dict:
    return {"stamp": _stamp(t_ns), "frame_id": frame_id}


def _transform(t_ns: int, parent: str, child: str, T: np.ndarray) -> dict:
    x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
    return {"header": _header(t_ns, parent), "child_frame_id": child,
            "transform": {"translation": dict(zip("xyz", map(float, T[:3, 3]), strict=True)),
                          "rotation": {"x": float(x), "y": float(y), "z": float(z),
                                       "w": float(w)}}}


@dataclass
class DriverLog:
    """What to write: depth frames (stamp ns, (H, W) uint16 mm), the pinhole intrinsics
    (w, h, fx, fy, cx, cy), joint states (stamps ns, names, positions (N, n)), static
    and dynamic transforms (parent, child, T) / (stamp, parent, child, T)."""

    depth: Sequence[tuple[int, np.ndarray]]
    intrinsics: tuple[int, int, float, float, float, float]
    joint_names: Sequence[str]
    joint_stamps: Sequence[int]
    joint_positions: np.ndarray
    static_tf: Sequence[tuple[str, str, np.ndarray]] = ()
    tf: Sequence[tuple[int, str, str, np.ndarray]] = ()
    depth_topic: str = "/camera/depth/image_rect_raw"
    info_topic: str = "/camera/depth/camera_info"
    joints_topic: str = "/joint_states"
    frame_id: str = "camera_depth_optical_frame"
    info_frame_id: str | None = None  # None: the images' frame_id
    extra: dict = field(default_factory=dict)


def write_driver_log(path: Path, log: DriverLog) -> Path:
    """Write ``log`` as an MCAP file (ros2 profile, CDR) in log-time order."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    events: list[tuple[int, int, str, str, dict]] = []
    w, h, fx, fy, cx, cy = log.intrinsics
    for t, d in log.depth:
        d = np.ascontiguousarray(d, dtype="<u2")
        events.append((t, 2, log.depth_topic, "sensor_msgs/msg/Image", {
            "header": _header(t, log.frame_id), "height": h, "width": w,
            "encoding": "16UC1", "is_bigendian": 0, "step": 2 * w, "data": d.tobytes()}))
        info_frame = log.frame_id if log.info_frame_id is None else log.info_frame_id
        events.append((t, 3, log.info_topic, "sensor_msgs/msg/CameraInfo", {
            "header": _header(t, info_frame), "height": h, "width": w,
            "distortion_model": "plumb_bob", "d": [0.0] * 5,
            "k": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            "r": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
            "p": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
            "binning_x": 0, "binning_y": 0,
            "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0,
                    "do_rectify": False}}))
    for t, q in zip(log.joint_stamps, log.joint_positions, strict=True):
        events.append((int(t), 1, log.joints_topic, "sensor_msgs/msg/JointState", {
            "header": _header(int(t), ""), "name": list(log.joint_names),
            "position": [float(v) for v in q], "velocity": [], "effort": []}))
    t0 = min(e[0] for e in events)
    if log.static_tf:
        events.append((t0, 0, "/tf_static", "tf2_msgs/msg/TFMessage", {"transforms": [
            _transform(t0, p, c, T) for p, c, T in log.static_tf]}))
    for t, p, c, T in log.tf:
        events.append((t, 1, "/tf", "tf2_msgs/msg/TFMessage",
                       {"transforms": [_transform(t, p, c, T)]}))
    events.sort(key=lambda e: (e[0], e[1]))
    with open(path, "wb") as f:
        writer = Writer(f)
        schemas = {}
        for name in {e[3] for e in events}:
            text, _ = ts.generate_msgdef(name, ros_version=2)
            schemas[name] = writer.register_msgdef(name, text)
        for t, _, topic, name, msg in events:
            writer.write_message(topic, schemas[name], msg, log_time=t, publish_time=t)
        writer.finish()
    return path
