"""Fitted shapes in the filters: pybullet_data robots rendered by pybullet next to an
obstacle, the segmentation mask as the truth, each method called directly
(``RobotFilter``) with the segments ``hri robot shapes`` fits."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools import config as cfg
from hri_tools.filtering.pipeline import RobotFilter
from hri_tools.filtering.shapes import METHODS
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import invert
from hri_tools.robot import load_robot
from hri_tools.robot.profile import profile_dict

RADIUS = 0.08  # obstacle sphere (m)
GAP = (0.03, 0.05)  # distance from the obstacle's surface to the robot's true geometry (m)
W, H = 320, 240
CAMERA = PinholeCamera(W, H, 280.0, 280.0, 159.5, 119.5)


def _place_obstacle(sim, start: np.ndarray) -> tuple[int, np.ndarray, float]:
    """A sphere (collision and visual) moved outwards from ``start`` (world) along
    rays until pybullet's closest points put it ``GAP`` from the robot's collision
    geometry: (body id, centre, gap)."""
    b = sim.b
    col = b.call("createCollisionShape", b.p.GEOM_SPHERE, radius=RADIUS)
    vis = b.call("createVisualShape", b.p.GEOM_SPHERE, radius=RADIUS)
    ob = b.call("createMultiBody", baseMass=0, baseCollisionShapeIndex=col,
                baseVisualShapeIndex=vis, basePosition=[5.0, 5.0, 5.0])
    for ang in np.linspace(0, 2 * np.pi, 16, endpoint=False):
        for elev in (0.0, 0.5, -0.5):
            ray = np.array([np.cos(ang) * np.cos(elev), np.sin(ang) * np.cos(elev),
                            np.sin(elev)])
            for dist in np.arange(0.05, 0.6, 0.005):
                c = start + dist * ray
                b.call("resetBasePositionAndOrientation", ob, c.tolist(), [0, 0, 0, 1])
                pts = b.call("getClosestPoints", sim.body, ob, 0.2)
                gap = min((p[8] for p in pts), default=np.inf)
                if gap >= GAP[0]:
                    if gap <= GAP[1] and c[2] > RADIUS:
                        return ob, c, float(gap)
                    break
    raise AssertionError("no place for the obstacle at the wanted gap")


@pytest.fixture(scope="module")
def measured(fitted, bullet_robot):
    """name → (gap (m), {method: [robot px removed, robot px, obstacle px removed,
    obstacle px]}), rendered once per robot."""
    cache: dict[str, tuple] = {}

    def get(name: str) -> tuple:
        if name not in cache:
            cache[name] = _measure(name, fitted, bullet_robot)
        return cache[name]

    return get


def _measure(name: str, fitted, bullet_robot) -> tuple[float, dict[str, np.ndarray]]:
    """Each method (λ = 5, capped cylinders) on two pybullet renderings of the robot at
    a random configuration, with the obstacle 3-5 cm from the robot's true (pybullet
    collision) geometry near the tool, by pybullet's closest points."""
    from hri_tools.sim.kinect import buffer_to_depth, look_at_pose, projection_matrix, view_matrix

    path, desc, fit = fitted(name)
    c = cfg.from_dict({"robot": profile_dict(fit, desc)})
    model = load_robot(c.robot)
    q = np.random.default_rng(3).uniform(np.maximum(model.lower, -2), np.minimum(model.upper, 2))
    sim = bullet_robot(path, model, q)
    b, body = sim.b, sim.body
    tip_name = model.chain(model.chain_names[0]).tip
    T_wr = sim.frame(tip_name) @ invert(model.link_poses(q)[tip_name])
    filters = {m: RobotFilter(model, m, 5, table=c.robot.segments, reach_margin=None,
                              min_range=0.1, max_range=10.0, cylinder_caps=True)
               for m in METHODS}
    tip = model.link_poses(q)[c.robot.target_link]
    ob, _, gap = _place_obstacle(sim, (T_wr @ tip)[:3, 3])
    totals = {m: np.zeros(4) for m in METHODS}
    for view in range(2):
        ang = np.pi * view + 0.4
        T_wc = look_at_pose([1.6 * np.cos(ang), 1.6 * np.sin(ang), 0.9], [0, 0, 0.4])
        _, _, _, depth, seg = b.call(
            "getCameraImage", W, H, viewMatrix=view_matrix(T_wc),
            projectionMatrix=projection_matrix(CAMERA, 0.1, 10.0),
            renderer=b.p.ER_TINY_RENDERER, shadow=0,
            flags=b.p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX)
        seg = np.asarray(seg).reshape(H, W)
        z = buffer_to_depth(np.asarray(depth, dtype=float).reshape(H, W), 0.1, 10.0)
        z[seg < 0] = 0.0
        who = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
        robot_px, ob_px = who == body, who == ob
        assert robot_px.sum() > 1000
        for m, f in filters.items():
            removed = f(z.astype(np.float32), CAMERA, invert(T_wr) @ T_wc, q).robot_mask
            totals[m] += [(removed & robot_px).sum(), robot_px.sum(),
                          (removed & ob_px).sum(), ob_px.sum()]
    b.call("removeBody", ob)
    return gap, totals


def _shares(totals: dict[str, np.ndarray]) -> dict[str, tuple[float, float]]:
    return {m: (round(hit / n_robot, 4), round(wrong / n_ob, 4))
            for m, (hit, n_robot, wrong, n_ob) in totals.items()}


@pytest.mark.parametrize("name", ["panda", "iiwa", "xarm6"])
def test_each_method_removes_the_robot(name, measured):
    """≥ 99 % of the robot's pixels removed by each method."""
    _, totals = measured(name)
    for m, (hit, n_robot, _, _) in totals.items():
        assert hit / n_robot >= 0.99, (name, m, _shares(totals))


class ObstacleRemovedError(AssertionError):
    """More than 0.5 % of the obstacle removed (the only failure the xfail accepts)."""


#: Measured (docs/own-robot.md): with the obstacle 3-5 cm from the true geometry, the
#: shapes around the Panda's hand and the xArm's last links reach it.
LOOSE = {"panda": "spheres 1.7 %, cylinders 4.5 %, ellipsoids 0.8 % of the obstacle",
         "xarm6": "spheres 14 %, cylinders 28 %, ellipsoids 11 % of the obstacle"}


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, raises=ObstacleRemovedError,
                                         reason=f"measured: {LOOSE[n]}"))
    if n in LOOSE else n for n in ("panda", "iiwa", "xarm6")])
def test_each_method_keeps_the_obstacle(name, measured):
    """≤ 0.5 % of the obstacle's pixels removed by each method, the obstacle 3-5 cm from
    the robot's true geometry (issue 15's bar; not met on the Panda and the xArm 6:
    strict xfail with the measured shares, so a fix shows)."""
    gap, totals = measured(name)
    assert GAP[0] <= gap <= GAP[1]
    for m, (_, _, wrong, n_ob) in totals.items():
        assert n_ob > 500, (name, n_ob)
        if wrong / n_ob > 0.005:
            raise ObstacleRemovedError(f"{name} {m}: gap {gap:.3f} m, {_shares(totals)}")
