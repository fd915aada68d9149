"""The fast path gives exactly the brute-force label image (seeded random scenes)."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.filtering import METHODS, RobotFilter, label_reference
from hri_tools.filtering import labels as lab
from hri_tools.filtering.fast import shape_windows
from hri_tools.filtering.segments import LinkSegments
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.sensing import depth_to_cloud

SIZES = [(64, 48), (80, 60), (97, 71)]


def near_robot_depth(rng: np.random.Generator, robot, q, cam: PinholeCamera,
                     T_bd: np.ndarray) -> np.ndarray:
    """Depths that put most points close to the robot's links: along each pixel's ray,
    the depth of closest approach to a random point of a random segment, jittered;
    plus uniform depths, zeros and out-of-range readings."""
    segs = robot.segments(q)
    h, w = cam.height, cam.width
    v, u = np.mgrid[0:h, 0:w]
    ray_d = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u, float)], -1)
    ray_b = ray_d @ T_bd[:3, :3].T
    o = T_bd[:3, 3]
    k = rng.integers(0, len(segs.names), size=(h, w))
    t = rng.random((h, w))[..., None]
    target = segs.ends[k, 0] + t * (segs.ends[k, 1] - segs.ends[k, 0])
    z = np.einsum("hwi,hwi->hw", target - o, ray_b) / np.einsum("hwi,hwi->hw", ray_b, ray_b)
    z = z + rng.normal(0.0, 0.12, size=(h, w))
    pick = rng.random((h, w))
    z = np.where(pick < 0.25, rng.uniform(0.3, 4.5, size=(h, w)), z)
    z[pick > 0.95] = 0.0
    z[(pick > 0.92) & (pick <= 0.95)] = 4.3
    return np.clip(z, 0.0, None)


def _setups(seed: int, robot, camera_pose):
    rng = np.random.default_rng(seed)
    w, h = SIZES[seed % len(SIZES)]
    cam = PinholeCamera(w, h, 0.9 * w, 0.9 * w, w / 2 - 0.5 + rng.normal(0, 2),
                        h / 2 - 0.5 + rng.normal(0, 2))
    T = camera_pose(rng)
    q = rng.uniform(robot.lower, robot.upper)
    depth = near_robot_depth(rng, robot, q, cam, T)
    if seed % 2:
        depth = np.rint(depth * 1000).astype(np.uint16)
    return rng, cam, T, q, depth


@pytest.mark.parametrize("seed", range(10))
def test_fast_equals_reference_random_scenes(robot, camera_pose, seed: int) -> None:
    rng, cam, T, q, depth = _setups(seed, robot, camera_pose)
    seen = np.zeros(5, dtype=int)
    for method in METHODS:
        kwargs = dict(lam=int(rng.integers(1, 8)), padding=float(rng.uniform(0, 0.05)),
                      reach_margin=[0.6, None, float(rng.uniform(0.0, 0.9))][seed % 3],
                      workspace=bool(seed % 4 != 1), cylinder_caps=bool(seed % 2),
                      min_height=[0.0, 0.05, float(rng.uniform(0.0, 0.8))][seed % 3])
        f = RobotFilter(robot, method, **kwargs)
        fast = f(depth, cam, T, q)
        ref = f(depth, cam, T, q, reference=True)
        np.testing.assert_array_equal(fast.labels, ref.labels, err_msg=f"{method} {kwargs}")
        assert lab.unlabelled(fast.labels) == 0
        seen += np.bincount(lab.classify(fast.labels).ravel(), minlength=5)
    assert np.all(seen[[0, 1, 2, 4]] > 0), seen  # every class occurs
    if seed % 3 != 1:
        assert seen[3] > 0


def test_fast_equals_reference_on_rendered_frames(robot, scene, camera_pose,
                                                  default_pose, kinect) -> None:
    rng = np.random.default_rng(11)
    cam = kinect.scaled(160, 120)
    for i in range(4):
        q = rng.uniform(robot.lower, robot.upper) * 0.7
        T = default_pose if i == 0 else camera_pose(rng)
        depth, _ = scene.render(cam, T, q)
        cloud = depth_to_cloud(depth, cam, T)
        for method in METHODS:
            f = RobotFilter(robot, method)
            labels, shapes = f.label_cloud(cloud, cam, T, q)
            enlarged = shapes.enlarged(f.reach_margin)
            np.testing.assert_array_equal(
                labels, label_reference(cloud, shapes, enlarged, f.workspace))
            assert lab.robot_mask(labels).sum() > 100


@pytest.mark.parametrize("method", METHODS)
def test_windows_hold_every_pixel_inside_a_shape(robot, camera_pose, method: str) -> None:
    for seed in range(3):
        _rng, cam, T, q, depth = _setups(100 + seed, robot, camera_pose)
        cloud = depth_to_cloud(depth, cam, T)
        f = RobotFilter(robot, method)
        for shapes in (f.shapes(q), f.shapes(q).enlarged(0.6)):
            win = shape_windows(shapes, cam, T)
            pts = cloud.points.reshape(-1, 3)
            ok = cloud.valid.ravel()
            v, u = np.divmod(np.arange(pts.shape[0]), cam.width)
            hits = 0
            for s in range(shapes.n_shapes):
                inside = ok.copy()
                inside[ok] = shapes.contains(pts[ok], s)
                hits += int(inside.sum())
                uu, vv = u[inside], v[inside]
                assert np.all((uu >= win[s, 0]) & (uu < win[s, 1])
                              & (vv >= win[s, 2]) & (vv < win[s, 3]))
            assert hits > 0


def test_zero_length_segment_is_handled(robot, camera_pose) -> None:
    from hri_tools.config import Segment

    table = dict(robot.config.segments)
    table["flange"] = Segment("arm_left_link_7_t", "arm_left_link_tool0", 0.06)  # same origin
    _rng, cam, T, q, depth = _setups(3, robot, camera_pose)
    for method in METHODS:
        f = RobotFilter(robot, method, table=table)
        segs: LinkSegments = f.segments(q)
        assert segs.lengths[-1] == 0.0
        np.testing.assert_array_equal(f(depth, cam, T, q).labels,
                                      f(depth, cam, T, q, reference=True).labels)


@pytest.mark.parametrize("method", METHODS)
def test_robot_points_equal_brute_force(robot, camera_pose, method: str) -> None:
    _rng, cam, T, q, depth = _setups(7, robot, camera_pose)
    f = RobotFilter(robot, method, lam=4, padding=0.01, cylinder_caps=True)
    cloud = depth_to_cloud(depth, cam, T)
    pts = cloud.points[cloud.valid]
    shapes = f.shapes(q)
    brute = np.zeros(len(pts), dtype=bool)
    for s in range(shapes.n_shapes):
        brute |= shapes.contains(pts, s)
    got = f.robot_points(pts, cam, T, q)
    np.testing.assert_array_equal(got, brute)
    assert 0 < got.sum() < len(pts)


def test_segment_plan_equals_padded_segments(robot) -> None:
    from hri_tools.filtering.segments import SegmentPlan, padded_segments

    rng = np.random.default_rng(5)
    per_link = {"arm_left_link_4_u": 0.02}
    plan = SegmentPlan(robot, 0.01, per_link)
    for _ in range(5):
        q = rng.uniform(robot.lower, robot.upper)
        a, b = plan.at(q), padded_segments(robot, q, 0.01, per_link)
        assert (a.names, a.links) == (b.names, b.links)
        np.testing.assert_array_equal(a.codes, b.codes)
        np.testing.assert_array_equal(a.ends, b.ends)
        np.testing.assert_array_equal(a.radii, b.radii)


@pytest.mark.parametrize("method", METHODS)
def test_removal_alone_equals_reference(robot, camera_pose, method: str) -> None:
    from hri_tools.filtering import fast

    for seed in range(3):
        _rng, cam, T, q, depth = _setups(200 + seed, robot, camera_pose)
        f = RobotFilter(robot, method, lam=3 + seed, cylinder_caps=bool(seed % 2))
        cloud = depth_to_cloud(depth, cam, T)
        shapes = f.shapes(q)
        labels = fast.initial_labels(cloud)
        fast.remove_robot(cloud, labels, shapes, cam, T)
        np.testing.assert_array_equal(labels, label_reference(cloud, shapes, None, None))
        assert lab.robot_mask(labels).sum() > 0
