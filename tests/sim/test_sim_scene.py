"""The scene moves pybullet's robot and obstacles only when they are looked at."""

from __future__ import annotations

import numpy as np

from hri_tools.sim.scenarios import load_scenario
from hri_tools.sim.scene import Scene


def test_capture_and_distances_see_the_current_state():
    sc = load_scenario("sim5")
    scene = Scene(sc.build_obstacles(), world=sc.world, sensor=sc.sensor_config(),
                  resolution=(80, 60), mode="inner_loop", dynamics="analytic", noise=False,
                  rgb=False)
    plant = scene.plant
    scene.reset(sc.q0_vector(plant.model))
    u = np.zeros(8)
    u[:] = [0.2, -0.3, 0.25, 0.3, -0.4, 0.3, 0.5, 0.6]
    for _ in range(150):
        scene.step(("arm_left", u))
    p, cid = scene.bullet.p, scene.bullet.cid
    moving = next(o for o in scene.obstacles if o.name == "moving")

    def robot_state():
        return np.array([s[0] for s in p.getJointStates(plant.body, plant._idx,
                                                        physicsClientId=cid)])

    def obstacle_position():
        return np.array(p.getBasePositionAndOrientation(moving.bodies[0],
                                                        physicsClientId=cid)[0])

    assert np.abs(robot_state() - plant.q()).max() > 0.01  # lazily not written yet
    assert not np.allclose(obstacle_position(), moving.path.position(scene.t))
    frame = scene.capture()
    np.testing.assert_array_equal(robot_state(), plant.q())
    np.testing.assert_allclose(obstacle_position(), moving.path.position(scene.t), atol=1e-12)
    assert frame.labels.shape == (60, 80)
    for _ in range(50):
        scene.step(("arm_left", u))
    scene.closest_distances()
    np.testing.assert_array_equal(robot_state(), plant.q())
    np.testing.assert_allclose(obstacle_position(), moving.path.position(scene.t), atol=1e-12)
    poses = scene.obstacle_poses()
    assert np.allclose(poses[-1][:3, 3], moving.path.position(scene.t))
    scene.close()
