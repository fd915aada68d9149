"""Out-of-reach crop (§4.3.3): the workspace ball bounds the robot; enlarged shapes."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.filtering import METHODS, LinkSegments, RobotFilter, Workspace, build_shapes
from hri_tools.filtering.reference import crop_keep


def _extreme_points(shapes, rng: np.random.Generator) -> np.ndarray:
    """Points on the surface of every shape, in random directions."""
    n = shapes.n_shapes
    dirs = rng.standard_normal((n, 8, 3))
    dirs /= np.linalg.norm(dirs, axis=2)[..., None]
    if shapes.method == "spheres":
        return (shapes.centres[:, None] + shapes.radii[:, None, None] * dirs).reshape(-1, 3)
    if shapes.method == "ellipsoids":
        local = dirs * np.stack([shapes.a, shapes.b, shapes.b], 1)[:, None]
        return (shapes.centres[:, None] + np.einsum("sij,skj->ski", shapes.frames, local)
                ).reshape(-1, 3)
    d = shapes.p2 - shapes.p1
    u = d / np.linalg.norm(d, axis=1)[:, None]
    perp = dirs - np.einsum("ski,si->sk", dirs, u)[..., None] * u[:, None]
    perp /= np.linalg.norm(perp, axis=2)[..., None]
    ends = np.where(rng.random((n, 8, 1)) < 0.5, shapes.p1[:, None], shapes.p2[:, None])
    return (ends + shapes.radii[:, None, None] * perp).reshape(-1, 3)


@pytest.mark.parametrize("method", METHODS)
def test_workspace_holds_every_shape_at_every_configuration(robot, method: str) -> None:
    rng = np.random.default_rng(5)
    f = RobotFilter(robot, method, padding=0.02, cylinder_caps=method == "cylinders")
    ws = f.workspace
    assert ws is not None and 1.0 < ws.radius < 2.0
    np.testing.assert_allclose(ws.centre[:2], 0.0, atol=1e-12)  # on the waist axis
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(robot.lower, robot.upper)
        pts = _extreme_points(f.shapes(q), rng)
        worst = max(worst, float(np.linalg.norm(pts - ws.centre, axis=1).max()))
    assert worst < ws.radius
    assert worst > 0.8 * ws.radius  # and it is not absurdly loose


def test_crop_keeps_points_near_shapes_inside_the_workspace() -> None:
    segs = LinkSegments(("s",), ("base_link",), np.array([1], np.uint16),
                        np.array([[[0.0, 0.0, 1.0], [0.4, 0.0, 1.0]]]), np.array([0.05]))
    for method in METHODS:
        shapes = build_shapes(method, segs, 5)
        enlarged = shapes.enlarged(0.3)
        pts = np.array([[0.2, 0.0, 1.3], [0.2, 0.0, 1.5], [0.2, 0.0, 0.9], [0.2, 0.0, 0.5]])
        keep = crop_keep(pts, enlarged, None)
        assert keep.tolist() == [True, False, True, False], method
        ws = Workspace(np.array([0.2, 0.0, 1.0]), 0.25)
        assert crop_keep(pts, enlarged, ws).tolist() == [False, False, True, False]


def test_enlarged_shapes_contain_the_margin(robot) -> None:
    """Every point within the margin of a shape is inside the enlarged shape."""
    rng = np.random.default_rng(9)
    q = rng.uniform(robot.lower, robot.upper)
    for method in METHODS:
        shapes = RobotFilter(robot, method).shapes(q)
        surf = _extreme_points(shapes, rng)
        d = rng.standard_normal(surf.shape)
        d /= np.linalg.norm(d, axis=1)[:, None]
        pts = surf + 0.599 * d
        assert crop_keep(pts, shapes.enlarged(0.6), None).all(), method


def test_reach_labels(robot, camera_pose) -> None:
    """With the crop, kept points lie near the robot; without it, nothing is out of reach."""
    from hri_tools.filtering import labels as lab
    from hri_tools.filtering.accuracy import near_robot

    rng = np.random.default_rng(4)
    from hri_tools.geometry.camera import PinholeCamera

    cam = PinholeCamera(80, 60, 72.0, 72.0, 39.5, 29.5)
    T = camera_pose(rng)
    q = rng.uniform(robot.lower, robot.upper)
    depth = rng.uniform(0.5, 4.0, size=(60, 80))
    on = RobotFilter(robot, "spheres", reach_margin=0.3)(depth, cam, T, q)
    off = RobotFilter(robot, "spheres", reach_margin=None)(depth, cam, T, q)
    assert (off.labels == lab.OUT_OF_REACH).sum() == 0
    assert (on.labels == lab.OUT_OF_REACH).sum() > 0
    np.testing.assert_array_equal(lab.robot_mask(on.labels), lab.robot_mask(off.labels))
    kept = on.labels == lab.KEPT
    segs = RobotFilter(robot).segments(q)
    far = ~near_robot(on.cloud.points, segs, distance=0.3 + 0.1)
    assert kept.sum() > 0 and not (kept & far).any()
