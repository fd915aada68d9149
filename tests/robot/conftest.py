"""Robots from pybullet_data with their fitted shapes (fitted once per run, shared by
the xdist workers), the robot loaded in pybullet at a configuration, and an in-process
``hri`` runner."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pybullet_data
import pytest

if TYPE_CHECKING:
    from hri_tools.sim.placement import BulletRobot

ROBOTS = {"panda": "franka_panda/panda.urdf", "iiwa": "kuka_iiwa/model.urdf",
          "xarm6": "xarm/xarm6_robot.urdf"}


def robot_urdf(name: str) -> str:
    """Path of a pybullet_data robot (pybullet_data is a hard dependency: a missing
    robot fails the test)."""
    path = os.path.join(pybullet_data.getDataPath(), ROBOTS[name])
    assert os.path.isfile(path), f"{ROBOTS[name]} is not in this pybullet_data"
    return path


@pytest.fixture(scope="session")
def fitted(tmp_path_factory):
    """name → (URDF path, RobotDescription, RobotFit), fitted on first use. Under
    pytest-xdist the workers share each fit through a pickle in this run's temporary
    folder: the first worker to need a robot fits it (under a lock), the others load
    its fit instead of repeating it (the three robot files may run on three workers)."""
    from hri_tools.robot import load_urdf

    shared = (tmp_path_factory.getbasetemp().parent / "robot_fits"
              if os.environ.get("PYTEST_XDIST_WORKER") else None)
    cache: dict[str, tuple] = {}

    def get(name: str) -> tuple:
        if name not in cache:
            path = robot_urdf(name)
            cache[name] = (path, load_urdf(path), _fit(path, name, shared))
        return cache[name]

    return get


def _fit(path: str, name: str, shared: Path | None):
    """``fit_robot(path)`` (its defaults), or the fit another worker pickled into
    ``shared`` (one file per robot, written whole: temp + rename, under a lock)."""
    import fcntl
    import pickle

    from hri_tools.robot.shape_fit import fit_robot

    if shared is None:
        return fit_robot(path)
    shared.mkdir(exist_ok=True)
    done = shared / f"{name}.pickle"
    with open(shared / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if done.exists():
            return pickle.loads(done.read_bytes())
        fit = fit_robot(path)
        partial = done.with_suffix(".partial")
        partial.write_bytes(pickle.dumps(fit))
        partial.replace(done)
        return fit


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


@pytest.fixture(scope="module")
def bullet_robot():
    """``load(path, model, q) →`` :class:`hri_tools.sim.placement.BulletRobot` (the
    library's, as ``scripts/own_robot_logs.py`` loads it); closed after the module."""
    from hri_tools.sim.placement import load_bullet_robot

    robots: list[BulletRobot] = []

    def load(path: str, model, q: np.ndarray) -> BulletRobot:
        robots.append(load_bullet_robot(path, model, q))
        return robots[-1]

    yield load
    for r in robots:
        r.close()
