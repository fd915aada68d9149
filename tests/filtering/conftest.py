"""Shared fixtures: the robot, a pybullet scene renderer with ground-truth labels,
camera poses looking at the robot."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.logs import LogReader, LogWriter, schemas
from hri_tools.robot import URDF_PATH, RobotModel, load_robot
from hri_tools.sim.kinect import buffer_to_depth, projection_matrix, view_matrix

KINECT = PinholeCamera(640, 480, 575.8, 575.8, 314.5, 235.5)


def look_at(pos, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Pose of an optical frame (z forward, x right, y down) at ``pos`` facing ``target``."""
    pos = np.asarray(pos, dtype=float)
    z = np.asarray(target, dtype=float) - pos
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, pos
    return T


class Scene:
    """The stand-in in pybullet plus box/sphere obstacles; renders depth (m) and
    ground-truth labels (0 background, link index + 1, 1000 + k obstacle k) with the
    TinyRenderer through an exact pinhole projection."""

    def __init__(self, model: RobotModel, near: float = 0.05, far: float = 8.0) -> None:
        self.model, self.near, self.far = model, near, far
        self.cid = pb.connect(pb.DIRECT)
        self.body = pb.loadURDF(str(URDF_PATH), useFixedBase=True, physicsClientId=self.cid)
        self.joint = {}
        link_of = {-1: model.root}
        for j in range(pb.getNumJoints(self.body, physicsClientId=self.cid)):
            info = pb.getJointInfo(self.body, j, physicsClientId=self.cid)
            self.joint[info[1].decode()] = j
            link_of[j] = info[12].decode()
        self.code = {k: model.links.index(v) + 1 for k, v in link_of.items()}
        self.obstacles: list[int] = []
        self.background: list[int] = []

    def add_box(self, centre, half, obstacle: bool = True) -> int:
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=list(half), physicsClientId=self.cid)
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half),
                                      physicsClientId=self.cid)
        b = pb.createMultiBody(0, col, vis, list(centre), physicsClientId=self.cid)
        (self.obstacles if obstacle else self.background).append(b)
        return b

    def add_sphere(self, centre, r: float) -> int:
        vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=r, physicsClientId=self.cid)
        col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=r, physicsClientId=self.cid)
        b = pb.createMultiBody(0, col, vis, list(centre), physicsClientId=self.cid)
        self.obstacles.append(b)
        return b

    def move(self, body: int, centre) -> None:
        pb.resetBasePositionAndOrientation(body, list(centre), [0, 0, 0, 1],
                                           physicsClientId=self.cid)

    def set_q(self, q) -> None:
        for i, name in enumerate(self.model.joint_names):
            pb.resetJointState(self.body, self.joint[name], float(q[i]), physicsClientId=self.cid)

    def render(self, camera: PinholeCamera, T_bd, q) -> tuple[np.ndarray, np.ndarray]:
        self.set_q(q)
        W, H, n, f = camera.width, camera.height, self.near, self.far
        img = pb.getCameraImage(W, H, view_matrix(T_bd), projection_matrix(camera, n, f),
                                renderer=pb.ER_TINY_RENDERER,
                                flags=pb.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
                                physicsClientId=self.cid)
        buf = np.reshape(np.asarray(img[3], dtype=float), (H, W))
        seg = np.reshape(np.asarray(img[4], dtype=np.int64), (H, W))
        z = buffer_to_depth(buf, n, f)  # the simulator's Kinect conversion
        z[seg < 0] = 0.0
        labels = np.zeros((H, W), np.uint16)
        hit = seg >= 0
        obj = np.where(hit, seg & ((1 << 24) - 1), -1)
        link = np.where(hit, (seg >> 24) - 1, -2)
        for k, c in self.code.items():
            labels[(obj == self.body) & (link == k)] = c
        for i, b in enumerate(self.obstacles):
            labels[obj == b] = 1000 + i
        return z, labels

    def close(self) -> None:
        pb.disconnect(self.cid)


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return load_robot()


@pytest.fixture(scope="module")
def scene(robot: RobotModel) -> Iterator[Scene]:
    s = Scene(robot)
    s.add_box([0.5, 0.0, -0.01], [3.0, 3.0, 0.01], obstacle=False)  # floor
    s.add_box([-1.6, 0.0, 1.5], [0.01, 3.0, 1.5], obstacle=False)  # back wall
    yield s
    s.close()


@pytest.fixture(scope="session")
def camera_pose() -> Callable[[np.random.Generator], np.ndarray]:
    """A random camera pose 1.6-3.2 m from the waist, 0.5-2 m high, facing the robot."""

    def make(rng: np.random.Generator) -> np.ndarray:
        az = rng.uniform(-1.3, 1.3)
        dist = rng.uniform(1.6, 3.2)
        pos = [dist * np.cos(az), dist * np.sin(az), rng.uniform(0.5, 2.0)]
        target = [rng.uniform(-0.2, 0.3), rng.uniform(-0.4, 0.4), rng.uniform(0.8, 1.3)]
        return look_at(pos, target)

    return make


@pytest.fixture(scope="session")
def kinect() -> PinholeCamera:
    return KINECT


@pytest.fixture(scope="session")
def default_pose() -> np.ndarray:
    """The experiments' placement: 2.25 m in front, 0.96 m high, facing the robot."""
    return look_at([2.25, 0.0, 0.96], [0.0, 0.0, 0.96])


def _small_log(path: Path, source: Path, n: int = 3, *, tf_static: bool = True,
              ground_truth: bool = True, joint_gap: tuple[int, int] | None = None,
              drop_joint: str | None = None) -> Path:
    """A short log made from a fixture's first ``n`` depth frames: depth, camera_info,
    joint states (optionally with a gap in log time or without a joint), optionally
    /tf_static and /ground_truth/camera_pose."""
    with LogReader(source) as r:
        cam = r.image_camera()
        tf = r.tf_static()
        depth = list(r.images(schemas.DEPTH_TOPIC))[:n]
        gt_poses = r.poses()
        js = r.joint_states()
        labels = {f.stamp_ns: np.array(f.array) for f in r.labels()}
    end = depth[-1].stamp_ns + 50_000_000
    with LogWriter(path, {"source": "test"}) as w:
        if tf_static:
            w.write_tf(depth[0].stamp_ns, [(p, c, T) for (p, c), T in tf.items()], static=True)
        names = list(js.names)
        keep = [i for i, nm in enumerate(names) if nm != drop_joint]
        for t, q in zip(js.stamps_ns, js.position, strict=True):
            if t > end:
                break
            if joint_gap and joint_gap[0] <= t <= joint_gap[1]:
                continue
            w.write_joint_state(int(t), [names[i] for i in keep], q[keep])
        for f in depth:
            w.write_camera_info(f.stamp_ns, cam.camera, cam.frame_id, schemas.DEPTH_INFO_TOPIC)
            w.write_depth(f.stamp_ns, np.array(f.array))
            w.write_labels(f.stamp_ns, labels[f.stamp_ns])
            if ground_truth:
                k = int(np.searchsorted(gt_poses.stamps_ns, f.stamp_ns))
                w.write_pose(schemas.GT_CAMERA_POSE_TOPIC, f.stamp_ns, "base_link",
                             gt_poses.poses[k])
    return path


@pytest.fixture(scope="session")
def small_log() -> Callable[..., Path]:
    """Factory of short logs cut from a fixture (see :func:`_small_log`)."""
    return _small_log
