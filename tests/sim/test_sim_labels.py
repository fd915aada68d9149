"""Ground-truth labels agree with the depth image and the geometry."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.geometry.transforms import transform_points
from hri_tools.sim.scenarios import load_scenario
from hri_tools.sim.scene import OBSTACLE_LABEL0, Scene


@pytest.fixture(scope="module")
def scene_frame():
    sc = load_scenario("sim1")
    scene = Scene(sc.build_obstacles(), world=sc.world, sensor=sc.sensor_config(), seed=0,
                  noise=False)
    scene.reset(sc.q0_vector(scene.plant.model))
    frame = scene.capture()
    yield scene, frame
    scene.close()


def _points(scene, frame, mask):
    v, u = np.nonzero(mask)
    cam = scene.kinect.depth_camera
    p_d = cam.back_project(u, v, frame.depth_true[v, u].astype(float))
    return transform_points(scene.kinect.T_bd, p_d), v, u


def _distance_to(scene, points, body, link):
    """pybullet distance from each point (a 1 mm probe sphere) to ``(body, link)``."""
    b = scene.bullet
    col = b.call("createCollisionShape", b.p.GEOM_SPHERE, radius=0.001)
    probe = b.call("createMultiBody", baseMass=0.0, baseCollisionShapeIndex=col)
    out = []
    for p in points:
        b.call("resetBasePositionAndOrientation", probe, p.tolist(), [0, 0, 0, 1])
        kw = {"linkIndexB": link} if link is not None else {}
        cps = b.call("getClosestPoints", probe, body, 1.0, **kw)
        out.append(min(c[8] for c in cps) + 0.001 if cps else np.inf)
    b.call("removeBody", probe)
    return np.array(out)


def test_robot_labelled_pixels_lie_on_their_link(scene_frame, rng):
    scene, frame = scene_frame
    plant = scene.plant
    robot_px = (frame.labels > 0) & (frame.labels < OBSTACLE_LABEL0)
    assert robot_px.sum() > 2000
    assert (frame.depth_true[robot_px] > 0).all()
    pts, v, u = _points(scene, frame, robot_px)
    pick = rng.choice(len(pts), 300, replace=False)
    dists = []
    for i in pick:
        name = plant.model.links[frame.labels[v[i], u[i]] - 1]
        dists.append(_distance_to(scene, pts[i:i + 1], plant.body, plant.link_index[name])[0])
    dists = np.array(dists)
    # on the surface, up to the renderer's tessellation of cylinders and spheres
    assert np.abs(dists).max() < 0.004
    assert np.median(np.abs(dists)) < 0.001


def test_obstacle_and_background_pixels(scene_frame, rng):
    scene, frame = scene_frame
    for k, o in enumerate(scene.obstacles):
        mask = frame.labels == OBSTACLE_LABEL0 + k
        assert mask.sum() > 20, o.name  # every sphere of sim1 is in view
        pts, _, _ = _points(scene, frame, mask)
        centre = o.path.position(0.0)
        np.testing.assert_allclose(np.linalg.norm(pts - centre, axis=1), o.radius, atol=0.003)
    bg = (frame.labels == 0) & (frame.depth_true > 0)
    pts, _, _ = _points(scene, frame, bg)
    np.testing.assert_allclose(pts[:, 2], 0.0, atol=1e-3)  # the floor, z = 0
    pick = pts[rng.choice(len(pts), 200, replace=False)]
    assert _distance_to(scene, pick, scene.plant.body, None).min() > 0.01


def test_label_names_follow_the_model(scene_frame):
    scene, _ = scene_frame
    labels = scene.labels()
    assert labels[1] == "base_link" and labels[1000] == scene.obstacles[0].name
    for name in scene.plant.link_index:  # pybullet's link order differs from the URDF's
        assert labels[scene.plant.link_label(name)] == name
    assert scene.plant.link_label("arm_left_target") == scene.plant.model.links.index(
        "arm_left_target") + 1
