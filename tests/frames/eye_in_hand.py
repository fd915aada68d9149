"""An eye-in-hand log: a Franka Panda (pybullet_data) with a depth camera fixed under its
hand (``panda_hand → camera_link → camera_depth_frame → camera_depth_optical_frame`` in
``/tf_static``, as realsense2_camera names them, no robot links on ``/tf``), the arm
moving so that the camera moves, with a box (an obstacle, not the robot) in view beside
the base, rendered by pybullet with its segmentation mask as the truth and written by
the official ``mcap`` writer (:mod:`driver_log`)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet_data
from driver_log import DriverLog, optical_rotation, write_driver_log

from hri_tools import config as cfg
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import homogeneous, invert
from hri_tools.robot import RobotModel, load_robot, load_urdf
from hri_tools.robot.profile import profile_dict
from hri_tools.robot.shape_fit import fit_robot

W, H = 320, 240
CAMERA = PinholeCamera(W, H, 280.0, 280.0, 159.5, 119.5)
NEAR, FAR = 0.01, 10.0
MIN_RANGE = 0.02  # the fingers are a few cm from the lens (m)
MOUNT_LINK = "panda_hand"
DEPTH_TOPIC = "/camera/depth/image_rect_raw"
FRAME_STAMPS_NS = [105_000_000 + k * 100_000_000 for k in range(6)]  # between joint samples
JOINT_STAMPS_NS = list(range(0, 710_000_000, 10_000_000))  # 100 Hz
BOX_CENTER = (0.32, 0.12, 0.06)  # m, world = the robot's root link
BOX_HALF_EXTENTS = (0.08, 0.12, 0.06)  # m


def panda_urdf() -> str:
    """pybullet_data's Panda (a hard dependency: missing, the test fails)."""
    path = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
    assert os.path.isfile(path), "franka_panda/panda.urdf is not in this pybullet_data"
    return path


def camera_mount() -> np.ndarray:
    """T_hand,optical: beside the hand, looking down past the fingers (optical frame)."""
    from hri_tools.sim.kinect import look_at_pose

    return look_at_pose([0.10, 0.0, -0.03], [0.0, 0.0, 0.10], up=[1.0, 0.0, 0.0])


def q_at(model: RobotModel, t_ns: int) -> np.ndarray:
    """The arm's motion: linear in joint space (so the logged joint states interpolate to
    exactly the rendered configuration), fingers open."""
    q = np.zeros(model.n)
    start = {"panda_joint2": -0.3, "panda_joint4": -2.2, "panda_joint6": 1.9,
             "panda_joint7": 0.8, "panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
    move = {"panda_joint1": 0.9, "panda_joint2": 0.25, "panda_joint6": -0.3,
            "panda_joint7": 0.6}
    s = t_ns / 1e9
    for name, v in start.items():
        q[model.joint_index(name)] = v
    for name, v in move.items():
        q[model.joint_index(name)] += v * s
    return np.clip(q, model.lower, model.upper)


@dataclass
class EyeInHand:
    """The written log, its configuration file, the model, and per frame the robot's and
    the box's pixels (pybullet segmentation) and the true T_bd."""

    log: Path
    config: Path
    config_data: dict
    model: RobotModel
    robot_px: list[np.ndarray]
    T_bd: list[np.ndarray]
    box_px: list[np.ndarray]


def make_eye_in_hand(folder: Path) -> EyeInHand:
    """Render and write the log (module docstring)."""
    import yaml

    from hri_tools.sim._bullet import Bullet, quiet
    from hri_tools.sim.kinect import buffer_to_depth, projection_matrix, view_matrix

    path = panda_urdf()
    data = {"robot": profile_dict(fit_robot(path), load_urdf(path)),
            "sensor": {"min_range": MIN_RANGE},
            "topics": {"depth": DEPTH_TOPIC}}
    model = load_robot(cfg.from_dict(data).robot)
    b = Bullet()
    try:
        with quiet():
            body = b.call("loadURDF", path, useFixedBase=True)
        shape = b.call("createCollisionShape", b.p.GEOM_BOX, halfExtents=BOX_HALF_EXTENTS)
        look = b.call("createVisualShape", b.p.GEOM_BOX, halfExtents=BOX_HALF_EXTENTS)
        box = b.call("createMultiBody", baseMass=0, baseCollisionShapeIndex=shape,
                     baseVisualShapeIndex=look, basePosition=BOX_CENTER)
        index = {}
        for i in range(b.call("getNumJoints", body)):
            info = b.call("getJointInfo", body, i)
            index[info[1].decode()] = i
            index[info[12].decode()] = i
        T_ho = camera_mount()
        depth, robot_px, box_px, T_bds = [], [], [], []
        for t in FRAME_STAMPS_NS:
            q = q_at(model, t)
            for n, v in zip(model.joint_names, q, strict=True):
                b.call("resetJointState", body, index[n], float(v))
            st = b.call("getLinkState", body, index[MOUNT_LINK], computeForwardKinematics=True)
            T_wh = homogeneous(np.array(b.p.getMatrixFromQuaternion(st[5])).reshape(3, 3),
                               st[4])
            T_wo = T_wh @ T_ho  # the base is fixed at the world origin: T_bd = T_wo
            _, _, _, buf, seg = b.call(
                "getCameraImage", W, H, viewMatrix=view_matrix(T_wo),
                projectionMatrix=projection_matrix(CAMERA, NEAR, FAR),
                renderer=b.p.ER_TINY_RENDERER, shadow=0,
                flags=b.p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX)
            seg = np.asarray(seg).reshape(H, W)
            z = buffer_to_depth(np.asarray(buf, dtype=float).reshape(H, W), NEAR, FAR)
            z[seg < 0] = 0.0
            who = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
            depth.append((t, np.round(z * 1000.0).astype(np.uint16)))
            robot_px.append(who == body)
            box_px.append(who == box)
            T_bds.append(T_wo)
    finally:
        b.close()
    T_link_opt = optical_rotation()  # camera_link → camera_depth_frame is the identity
    static = [(MOUNT_LINK, "camera_link", T_ho @ invert(T_link_opt)),
              ("camera_link", "camera_depth_frame", np.eye(4)),
              ("camera_depth_frame", "camera_depth_optical_frame", T_link_opt)]
    qs = np.array([q_at(model, t) for t in JOINT_STAMPS_NS])
    log = write_driver_log(folder / "eye_in_hand.mcap", DriverLog(
        depth=depth, intrinsics=(W, H, CAMERA.fx, CAMERA.fy, CAMERA.cx, CAMERA.cy),
        joint_names=model.joint_names, joint_stamps=JOINT_STAMPS_NS, joint_positions=qs,
        static_tf=static, depth_topic=DEPTH_TOPIC))
    config = folder / "panda.yaml"
    config.write_text(yaml.safe_dump(data, sort_keys=False))
    return EyeInHand(log, config, data, model, robot_px, T_bds, box_px)
