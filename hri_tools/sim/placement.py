"""An obstacle placed near any URDF robot, for test and documentation logs: a seeded
random configuration, the robot in a pybullet client of its own, and a sphere moved out
along rays until pybullet's closest points put it a given gap from the robot's collision
geometry (used by ``scripts/own_robot_logs.py`` and ``tests/robot``; the log itself is
written by :func:`hri_tools.sim.urdf_log.record_urdf_log`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.transforms import homogeneous
from hri_tools.robot import RobotModel
from hri_tools.sim._bullet import Bullet, quiet
from hri_tools.sim.urdf_log import UrdfLogError

Array = NDArray[np.float64]


def random_configuration(model: RobotModel, *, seed: int, bound: float = 2.0) -> Array:
    """A configuration (n,) of ``model`` (rad or m, URDF order), drawn uniformly from
    ``seed`` within each joint's limits clipped to ±``bound`` (rad or m)."""
    return np.random.default_rng(seed).uniform(np.maximum(model.lower, -bound),
                                               np.minimum(model.upper, bound))


@dataclass
class BulletRobot:
    """A URDF robot in its own pybullet DIRECT client, base fixed: ``bullet`` the
    client, ``body`` the robot's body id, ``index`` joint names and child-link names →
    pybullet joint index."""

    bullet: Bullet
    body: int
    index: dict[str, int]

    def frame(self, link: str) -> Array:
        """The URDF frame of ``link`` as pybullet places it (4×4, m, pybullet's world
        frame; the base frame is ``frame(l) @ inv(model.link_poses(q)[l])``)."""
        st = self.bullet.call("getLinkState", self.body, self.index[link],
                              computeForwardKinematics=True)
        return homogeneous(np.reshape(self.bullet.p.getMatrixFromQuaternion(st[5]), (3, 3)),
                           st[4])

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        self.bullet.close()


def load_bullet_robot(urdf: str | Path, model: RobotModel, q: ArrayLike) -> BulletRobot:
    """The robot of ``urdf`` (the file ``model`` was loaded from) in a new pybullet
    client, base fixed, each joint of ``model.joint_names`` set to ``q`` (rad or m, in
    that order)."""
    b = Bullet()
    with quiet():
        body = b.call("loadURDF", str(urdf), useFixedBase=True)
    index = {}
    for i in range(b.call("getNumJoints", body)):
        info = b.call("getJointInfo", body, i)
        index[info[1].decode()] = i
        index[info[12].decode()] = i
    for n, v in zip(model.joint_names, np.asarray(q, dtype=float), strict=True):
        b.call("resetJointState", body, index[n], float(v))
    return BulletRobot(b, body, index)


class SpherePlacement(NamedTuple):
    """Where :func:`place_sphere` put its sphere: ``body`` its pybullet body id (in
    the robot's client), ``centre_w`` (3,) its centre (m, pybullet's world frame),
    ``gap_m`` pybullet's distance from its surface to the robot's collision geometry
    (m)."""

    body: int
    centre_w: Array
    gap_m: float


def place_sphere(robot: BulletRobot, *, start_w: ArrayLike, radius: float,
                 gap: tuple[float, float]) -> SpherePlacement:
    """A sphere of ``radius`` (m; collision and visual shape, so that it renders)
    added to ``robot``'s client and moved out from ``start_w`` (3, m, world frame)
    along 48 rays (16 azimuths × elevations 0, ±0.5 rad), in 5 mm steps from 0.05 to
    0.6 m, each ray until pybullet's closest points put its surface ``gap[0]`` (m) or
    more from the robot's collision geometry: the first place found at most
    ``gap[1]`` (m) away with the sphere above z = ``radius`` (off a floor at z = 0).
    No random draw: the same robot and arguments give the same place. Raises
    :class:`UrdfLogError` (``gap``) when no ray gives one."""
    b = robot.bullet
    col = b.call("createCollisionShape", b.p.GEOM_SPHERE, radius=radius)
    vis = b.call("createVisualShape", b.p.GEOM_SPHERE, radius=radius)
    ob = b.call("createMultiBody", baseMass=0, baseCollisionShapeIndex=col,
                baseVisualShapeIndex=vis, basePosition=[5.0, 5.0, 5.0])
    start = np.asarray(start_w, dtype=float)
    for ang in np.linspace(0, 2 * np.pi, 16, endpoint=False):
        for elev in (0.0, 0.5, -0.5):
            ray = np.array([np.cos(ang) * np.cos(elev), np.sin(ang) * np.cos(elev),
                            np.sin(elev)])
            for dist in np.arange(0.05, 0.6, 0.005):
                c = start + dist * ray
                b.call("resetBasePositionAndOrientation", ob, c.tolist(), [0, 0, 0, 1])
                pts = b.call("getClosestPoints", robot.body, ob, 0.2)
                d = min((p[8] for p in pts), default=np.inf)
                if d >= gap[0]:
                    if d <= gap[1] and c[2] > radius:
                        return SpherePlacement(ob, c, float(d))
                    break
    b.call("removeBody", ob)
    raise UrdfLogError("gap", f"no place for a sphere of radius {radius:g} m "
                              f"{gap[0]:g}-{gap[1]:g} m from the robot's collision geometry "
                              f"along the rays from {np.round(start, 3).tolist()} (m)")
