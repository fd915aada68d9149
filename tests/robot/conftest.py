"""Robots from pybullet_data with their fitted shapes (fitted once per session), the
robot loaded in pybullet at a configuration, and an in-process ``hri`` runner."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet_data
import pytest

ROBOTS = {"panda": "franka_panda/panda.urdf", "iiwa": "kuka_iiwa/model.urdf",
          "xarm6": "xarm/xarm6_robot.urdf"}


def robot_urdf(name: str) -> str:
    """Path of a pybullet_data robot (pybullet_data is a hard dependency: a missing
    robot fails the test)."""
    path = os.path.join(pybullet_data.getDataPath(), ROBOTS[name])
    assert os.path.isfile(path), f"{ROBOTS[name]} is not in this pybullet_data"
    return path


@pytest.fixture(scope="session")
def fitted():
    """name → (URDF path, RobotDescription, RobotFit), fitted on first use."""
    from hri_tools.robot import load_urdf
    from hri_tools.robot.shape_fit import fit_robot

    cache: dict[str, tuple] = {}

    def get(name: str) -> tuple:
        if name not in cache:
            path = robot_urdf(name)
            cache[name] = (path, load_urdf(path), fit_robot(path))
        return cache[name]

    return get


@pytest.fixture()
def hri(capsys):
    """Run ``hri ARGS`` in-process → (exit code, stdout, stderr)."""
    from cli.common import run
    from cli.main import hri as group

    def call(*args: object) -> tuple[int, str, str]:
        capsys.readouterr()
        code = run(group, [str(a) for a in args])
        cap = capsys.readouterr()
        return code, cap.out, cap.err

    return call


@dataclass
class BulletRobot:
    """A URDF loaded in pybullet (fixed base) with its joints set to ``q``: ``b`` the
    client, ``body`` its id, ``index`` joint and child-link names → pybullet index."""

    b: Any
    body: int
    index: dict[str, int]

    def frame(self, link: str) -> np.ndarray:
        """The URDF frame of ``link`` (4×4, world) as pybullet places it."""
        from hri_tools.geometry.transforms import homogeneous

        st = self.b.call("getLinkState", self.body, self.index[link],
                         computeForwardKinematics=True)
        return homogeneous(np.array(self.b.p.getMatrixFromQuaternion(st[5])).reshape(3, 3),
                           st[4])


@pytest.fixture(scope="module")
def bullet_robot():
    """``load(path, model, q) → BulletRobot``; the clients are closed after the module."""
    from hri_tools.sim._bullet import Bullet, quiet

    clients = []

    def load(path: str, model, q: np.ndarray) -> BulletRobot:
        b = Bullet()
        clients.append(b)
        with quiet():
            body = b.call("loadURDF", path, useFixedBase=True)
        index = {}
        for i in range(b.call("getNumJoints", body)):
            info = b.call("getJointInfo", body, i)
            index[info[1].decode()] = i
            index[info[12].decode()] = i
        for n, v in zip(model.joint_names, q, strict=True):
            b.call("resetJointState", body, index[n], float(v))
        return BulletRobot(b, body, index)

    yield load
    for b in clients:
        b.close()
