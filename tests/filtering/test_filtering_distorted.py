"""A distorted camera (plumb_bob, rational_polynomial) through the whole filter: the
fast path equals the brute force, windows hold every pixel inside a shape, the
obstacle points equal the label image's, and the rays are the distorted ones."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.filtering import METHODS, RobotFilter
from hri_tools.filtering import labels as lab
from hri_tools.filtering.fast import shape_windows
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.distortion import DistortedCamera
from hri_tools.sensing import depth_to_cloud, depth_to_cloud_reference

LENSES = [("plumb_bob", (0.12, -0.25, 0.001, -0.0008, 0.09)),
          ("plumb_bob", (-0.28, 0.07, 0.0015, -0.001, 0.0)),  # barrel, as a Kinect's
          ("rational_polynomial", (0.5, 0.1, 0.0012, -0.0007, 0.0, 0.1, 0.0, 0.0))]
SIZES = [(64, 48), (80, 60), (97, 71)]


def _camera(seed: int) -> DistortedCamera:
    rng = np.random.default_rng(seed)
    w, h = SIZES[seed % len(SIZES)]
    model, d = LENSES[seed % len(LENSES)]
    return DistortedCamera(w, h, 0.55 * w, 0.55 * w, w / 2 - 0.5 + rng.normal(0, 2),
                           h / 2 - 0.5 + rng.normal(0, 2), model, d)


def near_robot_depth(rng: np.random.Generator, robot, q, cam: PinholeCamera,
                     T_bd: np.ndarray) -> np.ndarray:
    """Depths that put most points close to the robot's links, along each pixel's
    true (undistorted) ray; plus uniform depths, zeros and out-of-range readings."""
    segs = robot.segments(q)
    h, w = cam.height, cam.width
    ray_d = np.concatenate([cam.rays, np.ones((h, w, 1))], -1)
    ray_b = ray_d @ T_bd[:3, :3].T
    k = rng.integers(0, len(segs.names), size=(h, w))
    t = rng.random((h, w))[..., None]
    target = segs.ends[k, 0] + t * (segs.ends[k, 1] - segs.ends[k, 0])
    z = np.einsum("hwi,hwi->hw", target - T_bd[:3, 3], ray_b) / \
        np.einsum("hwi,hwi->hw", ray_b, ray_b)
    z = z + rng.normal(0.0, 0.08, size=(h, w))
    pick = rng.random((h, w))
    z = np.where(pick < 0.25, rng.uniform(0.3, 4.5, size=(h, w)), z)
    z[pick > 0.95] = 0.0
    z[(pick > 0.92) & (pick <= 0.95)] = 4.3
    return np.clip(z, 0.0, None)


def _setup(seed: int, robot, camera_pose):
    rng = np.random.default_rng(seed)
    cam = _camera(seed)
    T = camera_pose(rng)
    q = rng.uniform(robot.lower, robot.upper)
    depth = near_robot_depth(rng, robot, q, cam, T)
    depth = np.rint(depth * 1000).astype(np.uint16) if seed % 2 else depth.astype(np.float32)
    return rng, cam, T, q, depth


@pytest.mark.parametrize("seed", range(3))
def test_box_windows_hold_every_pixel_whose_ray_meets_the_box(seed: int) -> None:
    """Brute force on the pixel grid: every pixel whose undistorted ray passes through
    a random camera-frame box lies in the box's window; and the window is, within its
    ±1 px of slack, the columns holding a ray whose x/z is in the box's x/z range by
    the rows holding one whose y/z is in its y/z range (the bound is exact per axis;
    with a curved lens it can be wider than the hit pixels' bounding box)."""
    from hri_tools.filtering.windows import pixel_windows

    cam = _camera(seed)
    assert cam.n_invalid_rays == 0
    rng = np.random.default_rng(seed)
    c = np.column_stack([rng.uniform(-1.5, 1.5, 60), rng.uniform(-1.1, 1.1, 60),
                         rng.uniform(0.6, 3.5, 60)])
    half = rng.uniform(0.02, 0.3, (60, 3))
    win = pixel_windows(c - half, c + half, cam, 0.4, 4.0)
    rx, ry = cam.rays[..., 0], cam.rays[..., 1]
    inside = 0
    for (x0, y0, z0), (x1, y1, z1), (u0, u1, v0, v1) in zip(c - half, c + half, win,
                                                            strict=True):
        z0, z1 = max(z0, 0.4), min(z1, 4.0)
        # a ray p = z (rx, ry, 1) meets the box iff some z in [z0, z1] has x, y inside
        lo = np.maximum.reduce([np.full_like(rx, z0), np.where(rx > 0, x0 / rx, -np.inf),
                                np.where(rx < 0, x1 / rx, -np.inf),
                                np.where(ry > 0, y0 / ry, -np.inf),
                                np.where(ry < 0, y1 / ry, -np.inf)])
        hi = np.minimum.reduce([np.full_like(rx, z1), np.where(rx > 0, x1 / rx, np.inf),
                                np.where(rx < 0, x0 / rx, np.inf),
                                np.where(ry > 0, y1 / ry, np.inf),
                                np.where(ry < 0, y0 / ry, np.inf)])
        hit = (lo <= hi) & ((rx != 0) | ((x0 <= 0) & (x1 >= 0))) & \
            ((ry != 0) | ((y0 <= 0) & (y1 >= 0)))
        vv, uu = np.nonzero(hit)
        if len(uu) == 0:
            continue
        inside += 1
        assert uu.min() >= u0 and uu.max() < u1 and vv.min() >= v0 and vv.max() < v1
        t = [x0 / z0, x0 / z1, x1 / z0, x1 / z1]
        s = [y0 / z0, y0 / z1, y1 / z0, y1 / z1]
        cols = np.flatnonzero(((rx >= min(t)) & (rx <= max(t))).any(axis=0))
        rows = np.flatnonzero(((ry >= min(s)) & (ry <= max(s))).any(axis=1))
        assert u0 >= cols.min() - 1 and u1 <= cols.max() + 2
        assert v0 >= rows.min() - 1 and v1 <= rows.max() + 2
    assert inside > 20


def test_cloud_uses_the_undistorted_rays() -> None:
    cam = _camera(0)
    T = np.eye(4)
    T[:3, 3] = [0.1, -0.2, 0.3]
    depth = np.linspace(0.5, 3.5, cam.width * cam.height).reshape(cam.height, cam.width)
    depth[3, 4] = 0.0
    fast = depth_to_cloud(depth, cam, T)
    ref = depth_to_cloud_reference(depth, cam, T)
    np.testing.assert_array_equal(fast.status, ref.status)
    np.testing.assert_allclose(fast.points[fast.valid], ref.points[ref.valid], atol=1e-12)
    # the camera-frame points project through the distortion onto their pixels
    p_d = fast.points.reshape(-1, 3) - T[:3, 3]
    uv = cam.project(p_d[fast.valid.ravel()])
    v, u = np.nonzero(fast.valid)
    np.testing.assert_allclose(uv, np.stack([u, v], -1), atol=1e-7)
    pin = depth_to_cloud(depth, cam.pinhole(), T)  # not the pinhole's
    assert np.nanmax(np.abs(pin.points - fast.points)) > 0.01


def test_pixels_without_a_ray_are_no_reading(robot) -> None:
    # beyond the fold of r − 0.5 r³ (r_d > 0.544) the model has no inverse
    cam = DistortedCamera(40, 30, 20.0, 20.0, 19.5, 14.5, "plumb_bob", (-0.5, 0, 0, 0, 0))
    assert 0 < cam.n_invalid_rays < 40 * 30
    depth = np.full((30, 40), 2.0)
    cloud = depth_to_cloud(depth, cam, np.eye(4))
    bad = np.isnan(cam.rays[..., 0])
    assert (cloud.status[bad] == 1).all() and (cloud.status[~bad] == 0).all()
    np.testing.assert_array_equal(depth_to_cloud_reference(depth, cam, np.eye(4)).status,
                                  cloud.status)
    f = RobotFilter(robot, "spheres", reach_margin=None)
    got = f.obstacles(depth, cam, np.eye(4), np.zeros(robot.n))
    assert not np.isin(got.index, np.flatnonzero(bad)).any()


@pytest.mark.parametrize("seed", range(6))
def test_fast_equals_reference_on_distorted_cameras(robot, camera_pose, seed: int) -> None:
    rng, cam, T, q, depth = _setup(seed, robot, camera_pose)
    seen = np.zeros(5, dtype=int)
    for method in METHODS:
        kwargs = dict(lam=int(rng.integers(1, 8)), padding=float(rng.uniform(0, 0.05)),
                      reach_margin=[0.6, None, float(rng.uniform(0.0, 0.9))][seed % 3],
                      workspace=bool(seed % 4 != 1), cylinder_caps=bool(seed % 2))
        f = RobotFilter(robot, method, **kwargs)
        fast = f(depth, cam, T, q)
        ref = f(depth, cam, T, q, reference=True)
        np.testing.assert_array_equal(fast.labels, ref.labels, err_msg=f"{method} {kwargs}")
        seen += np.bincount(lab.classify(fast.labels).ravel(), minlength=5)
        got = f.obstacles(depth, cam, T, q, with_robot=True)
        np.testing.assert_array_equal(got.points, fast.kept_points())
        assert got.n_robot == int(fast.robot_mask.sum())
        np.testing.assert_array_equal(got.robot_points, fast.removed_points())
        inside = f.robot_points(fast.cloud.valid_points(), cam, T, q)
        np.testing.assert_array_equal(inside, fast.robot_mask[fast.cloud.valid])
    assert seen[1] > 50, seen  # robot pixels occur


@pytest.mark.parametrize("method", METHODS)
def test_windows_hold_every_pixel_inside_a_shape(robot, camera_pose, method: str) -> None:
    for seed in range(3):
        _rng, cam, T, q, depth = _setup(200 + seed, robot, camera_pose)
        cloud = depth_to_cloud(depth, cam, T)
        f = RobotFilter(robot, method)
        hits = 0
        areas = []
        for shapes in (f.shapes(q), f.shapes(q).enlarged(0.6)):
            win = shape_windows(shapes, cam, T)
            areas.append((win[:, 1] - win[:, 0]) * (win[:, 3] - win[:, 2]))
            pts = cloud.points.reshape(-1, 3)
            ok = cloud.valid.ravel()
            v, u = np.divmod(np.arange(pts.shape[0]), cam.width)
            for s in range(shapes.n_shapes):
                inside = ok.copy()
                inside[ok] = shapes.contains(pts[ok], s)
                hits += int(inside.sum())
                uu, vv = u[inside], v[inside]
                assert np.all((uu >= win[s, 0]) & (uu < win[s, 1])
                              & (vv >= win[s, 2]) & (vv < win[s, 3])), (seed, s)
        assert hits > 0
        # and the robot's shapes get windows, not the whole image
        assert np.median(areas[0]) < 0.25 * cam.width * cam.height


@pytest.mark.parametrize("method", METHODS)
def test_removal_alone_equals_reference(robot, camera_pose, method: str) -> None:
    from hri_tools.filtering import fast, label_reference

    for seed in range(3):
        _rng, cam, T, q, depth = _setup(300 + seed, robot, camera_pose)
        f = RobotFilter(robot, method, lam=3 + seed, cylinder_caps=bool(seed % 2))
        cloud = depth_to_cloud(depth, cam, T)
        shapes = f.shapes(q)
        labels = fast.initial_labels(cloud)
        fast.remove_robot(cloud, labels, shapes, cam, T)
        np.testing.assert_array_equal(labels, label_reference(cloud, shapes, None, None))
        assert lab.robot_mask(labels).sum() > 0
