"""Obstacle points straight from depth equal the label image's kept points."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.filtering import METHODS, RobotFilter
from hri_tools.filtering import labels as lab
from tests.filtering.test_filtering_fast import _setups


@pytest.mark.parametrize("seed", range(8))
def test_obstacles_equal_kept_points(robot, camera_pose, seed: int) -> None:
    rng, cam, T, q, depth = _setups(seed, robot, camera_pose)
    for method in METHODS:
        f = RobotFilter(robot, method, lam=int(rng.integers(1, 7)),
                        padding=float(rng.uniform(0, 0.05)),
                        reach_margin=[0.6, None, float(rng.uniform(0.0, 0.9))][seed % 3],
                        workspace=bool(seed % 4 != 1), cylinder_caps=bool(seed % 2),
                        min_height=[0.0, 0.05, float(rng.uniform(0.0, 0.8))][seed % 3])
        res = f(depth, cam, T, q)
        got = f.obstacles(depth, cam, T, q, with_robot=True)
        flat = np.flatnonzero(res.labels.ravel() == lab.KEPT)
        np.testing.assert_array_equal(got.index, flat)
        np.testing.assert_array_equal(got.points, res.kept_points())
        assert got.n_robot == int(res.robot_mask.sum())
        np.testing.assert_array_equal(got.robot_points, res.removed_points())
        assert len(got.points) > 0 and got.n_robot > 0
        plain = f.obstacles(depth, cam, T, q)
        assert plain.robot_points is None and plain.n_robot == got.n_robot


def test_obstacles_on_two_threads_equal_one(robot, camera_pose) -> None:
    _rng, cam, T, q, depth = _setups(4, robot, camera_pose)
    for method in METHODS:
        one = RobotFilter(robot, method, threads=1).obstacles(depth, cam, T, q, True)
        two = RobotFilter(robot, method, threads=2).obstacles(depth, cam, T, q, True)
        np.testing.assert_array_equal(one.points, two.points)
        np.testing.assert_array_equal(one.index, two.index)
        np.testing.assert_array_equal(one.robot_points, two.robot_points)
