"""The scene moves pybullet's robot and obstacles only when pybullet is read."""

from __future__ import annotations

import numpy as np

from hri_tools.sim.scenarios import load_scenario
from hri_tools.sim.scene import Scene


def test_pybullet_is_current_whenever_it_is_read():
    """Steps and compiled distance queries leave pybullet alone; a render, fetching
    ``scene.bullet`` (then getClosestPoints through it) and ``scene.sync()`` see the
    robot and the obstacles as they are now."""
    sc = load_scenario("sim5")
    scene = Scene(sc.build_obstacles(), world=sc.world, sensor=sc.sensor_config(),
                  resolution=(80, 60), mode="inner_loop", dynamics="analytic", noise=False,
                  rgb=False)
    plant = scene.plant
    scene.reset(sc.q0_vector(plant.model))
    u = np.zeros(8)
    u[:] = [0.2, -0.3, 0.25, 0.3, -0.4, 0.3, 0.5, 0.6]
    kept = scene.bullet  # a handle kept across steps sees pybullet's copy as it is
    p, cid = kept.p, kept.cid
    moving = next(o for o in scene.obstacles if o.name == "moving")

    def robot_state():
        return np.array([s[0] for s in p.getJointStates(plant.body, plant._idx,
                                                        physicsClientId=cid)])

    def obstacle_position():
        return np.array(p.getBasePositionAndOrientation(moving.bodies[0],
                                                        physicsClientId=cid)[0])

    def stale():
        return (np.abs(robot_state() - plant.q()).max() > 0.01
                and not np.allclose(obstacle_position(), moving.path.position(scene.t)))

    def current():
        np.testing.assert_array_equal(robot_state(), plant.q())
        np.testing.assert_allclose(obstacle_position(), moving.path.position(scene.t),
                                   atol=1e-12)

    def advance():
        for _ in range(150):
            scene.step(("arm_left", u))

    advance()
    assert stale()  # lazily not written yet
    frame = scene.capture()
    current()
    assert frame.labels.shape == (60, 80)
    advance()
    d = scene.closest_distances()
    scene.least_distances({"arm_left_link_4_u"})
    assert stale()  # the compiled ground truth reads nothing from pybullet
    bullet = scene.bullet  # fetching the client syncs it
    current()
    # getClosestPoints through it: the current robot, as the compiled distances
    k = scene.obstacle_names.index("moving")
    pts = bullet.call("getClosestPoints", plant.body, moving.bodies[0], 5.0)
    assert abs(min(c[8] for c in pts) - d.d[:, k].min()) < 0.0015
    advance()
    scene.sync()
    current()
    advance()
    plant.closest_distances(method="pybullet")  # the reference syncs before it reads
    current()
    poses = scene.obstacle_poses()
    assert np.allclose(poses[-1][:3, 3], moving.path.position(scene.t))
    scene.close()
