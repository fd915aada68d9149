"""Scripted motions: references and their tracking on the plant."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.sim.motion import CircleReference, WaypointReference, min_jerk
from hri_tools.sim.plant import Plant
from hri_tools.sim.scenarios import load_scenario


def test_min_jerk_profile():
    assert min_jerk(0.0) == (0.0, 0.0) and min_jerk(1.0) == (1.0, 0.0)
    s, ds = min_jerk(0.5)
    assert s == pytest.approx(0.5) and ds == pytest.approx(1.875)
    h = 1e-6  # ds/dτ is the derivative of s
    assert (min_jerk(0.3 + h)[0] - min_jerk(0.3 - h)[0]) / (2 * h) == pytest.approx(
        min_jerk(0.3)[1])


def test_waypoint_reference_passes_every_waypoint_and_pauses():
    p0 = np.zeros(3)
    wps = np.array([[0.2, 0, 0], [0.2, 0.1, 0]])
    ref = WaypointReference(p0, wps, speed=0.1, hold=0.5)
    assert ref.duration == pytest.approx(2.0 + 1.0 + 2 * 0.5)
    np.testing.assert_allclose(ref.at(2.0)[0], wps[0])
    np.testing.assert_allclose(ref.at(2.3)[1], 0.0)  # pausing
    np.testing.assert_allclose(ref.at(10.0)[0], wps[1])
    h = 1e-6
    v_fd = (ref.at(1.0 + h)[0] - ref.at(1.0 - h)[0]) / (2 * h)
    np.testing.assert_allclose(ref.at(1.0)[1], v_fd, atol=1e-6)


def test_circle_reference_velocity_is_the_derivative():
    ref = CircleReference(np.array([0, 0.5, 1.0]), np.array([0, 0.6, 1.0]),
                          np.array([1.0, 0, 0]), 8.0)
    assert ref.radius == pytest.approx(0.1)
    h = 1e-6
    for t in (0.0, 1.3, 5.0):
        v_fd = (ref.at(t + h)[0] - ref.at(t - h)[0]) / (2 * h)
        np.testing.assert_allclose(ref.at(t)[1], v_fd, atol=1e-6)
    np.testing.assert_allclose(ref.at(8.0)[0], [0, 0.6, 1.0], atol=1e-12)


@pytest.mark.parametrize("name", ["sim2", "sim4"])
def test_scripted_task_motion_tracks_the_reference(robot, name):
    """Resolved-rate IK on the 500 Hz inner-loop plant follows the task path
    to a millimetre and holds the start orientation in pose tasks."""
    sc = load_scenario(name)
    motion = sc.build_motion(robot)
    ref = sc.reference()
    plant = Plant("inner_loop")
    plant.reset(sc.q0_vector(robot))
    chain, idx = robot.chain("arm_left"), robot.chain_indices("arm_left")
    R0 = chain.link_pose(plant.q()[idx])[:3, :3]
    worst = worst_rot = 0.0
    for _ in range(round(4.0 / plant.dt)):
        plant.step(motion.command(plant.t, plant.q()))
        T = chain.link_pose(plant.q()[idx])
        worst = max(worst, float(np.linalg.norm(T[:3, 3] - ref.at(plant.t)[0])))
        worst_rot = max(worst_rot, float(np.linalg.norm(T[:3, :3] - R0)))
    assert worst < 1e-3
    assert worst_rot < 1e-2
    plant.close()
