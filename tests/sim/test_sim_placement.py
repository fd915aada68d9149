"""hri_tools.sim.placement: placing a sphere near a robot (scripts/own_robot_logs.py,
tests/robot/test_robot_shape_filter.py): the seeded configuration, the robot in
pybullet, and the sphere at a gap from its collision geometry or one error."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from hri_tools.geometry.transforms import invert
from hri_tools.robot import load_robot
from hri_tools.sim.placement import load_bullet_robot, place_sphere, random_configuration
from hri_tools.sim.urdf_log import (
    UrdfLogError,
)

PANDA = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
PROFILE = Path(__file__).resolve().parents[2] / "fixtures" / "panda.yaml"


@pytest.fixture(scope="module")
def panda():
    from hri_tools import config as cfg

    model = load_robot(cfg.load(PROFILE).robot)  # its URDF: pybullet_data's Panda
    q = random_configuration(model, seed=3)
    robot = load_bullet_robot(PANDA, model, q)
    yield model, q, robot
    robot.close()


def test_random_configuration_is_seeded_and_inside_the_clipped_limits(panda):
    model, q, _ = panda
    assert np.array_equal(q, random_configuration(model, seed=3))
    assert not np.array_equal(q, random_configuration(model, seed=4))
    lo, hi = np.maximum(model.lower, -2.0), np.minimum(model.upper, 2.0)
    assert np.all((lo <= q) & (q <= hi))
    wide = random_configuration(model, seed=3, bound=0.1)
    assert np.all(np.abs(wide) <= 0.1 + 1e-15)


def test_the_frames_are_the_models_forward_kinematics(panda):
    """pybullet's link frames, brought to the base by one of them, equal the model's FK
    (to 1e-6: pybullet keeps link orientations to about 1e-8)."""
    model, q, robot = panda
    poses = model.link_poses(q)
    T_wr = robot.frame("panda_link1") @ invert(poses["panda_link1"])
    for link in ("panda_link4", "panda_link7", "panda_hand"):
        assert invert(T_wr) @ robot.frame(link) == pytest.approx(poses[link], abs=1e-6), link


def test_the_sphere_keeps_the_gap_by_pybullets_closest_points(panda):
    _, _, robot = panda
    b = robot.bullet
    start = robot.frame("panda_hand")[:3, 3]
    placed = place_sphere(robot, start_w=start, radius=0.08, gap=(0.03, 0.05))
    pts = b.call("getClosestPoints", robot.body, placed.body, 1.0)
    assert min(p[8] for p in pts) == pytest.approx(placed.gap_m, abs=1e-12)
    assert 0.03 <= placed.gap_m <= 0.05 and placed.centre_w[2] > 0.08
    b.call("removeBody", placed.body)


def test_no_place_is_one_error_naming_the_gap_and_leaves_no_body(panda):
    _, _, robot = panda
    b = robot.bullet
    bodies = b.call("getNumBodies")
    with pytest.raises(UrdfLogError) as err:
        place_sphere(robot, start_w=[0.0, 0.0, 0.5], radius=0.08, gap=(10.0, 11.0))
    assert err.value.field == "gap" and "no place for a sphere of radius 0.08 m" in str(err.value)
    assert b.call("getNumBodies") == bodies
