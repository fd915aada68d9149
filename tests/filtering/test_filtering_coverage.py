"""Collision geometry sampling, and whether the default radii cover the stand-in."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from hri_tools.filtering import METHODS, LinkSegments, RobotFilter, build_shapes
from hri_tools.filtering.coverage import coverage, needed_radius
from hri_tools.filtering.reference import owner_segment
from hri_tools.filtering.urdf_geometry import collision_geometry, sample_links, sample_surface
from hri_tools.geometry.transforms import invert, transform_points
from hri_tools.robot import URDF_PATH


def test_parses_every_collision_element() -> None:
    prims = collision_geometry(URDF_PATH)
    assert len(prims) == URDF_PATH.read_text().count("<collision>")
    kinds = {p.kind for p in prims}
    assert kinds == {"box", "cylinder", "sphere"}
    assert {p.link for p in prims if p.kind == "sphere"} == {"arm_left_target"}


def test_samples_lie_on_the_primitive_surfaces() -> None:
    rng = np.random.default_rng(0)
    for p in collision_geometry(URDF_PATH)[:8]:
        local = transform_points(invert(p.origin), sample_surface(p, 500, rng))
        if p.kind == "box":
            half = np.array(p.size) / 2
            assert np.all(np.abs(local) <= half + 1e-12)
            assert np.all(np.isclose(np.abs(local), half).any(axis=1))
        elif p.kind == "cylinder":
            r, h = p.size
            rho = np.hypot(local[:, 0], local[:, 1])
            on_side = np.isclose(rho, r) & (np.abs(local[:, 2]) <= h / 2 + 1e-12)
            on_cap = np.isclose(np.abs(local[:, 2]), h / 2) & (rho <= r + 1e-12)
            assert np.all(on_side | on_cap)
            assert 0.2 < on_side.mean() < 1.0


def test_samples_touch_the_robot_in_pybullet(robot) -> None:
    """Independent check of parsing and placement: each sampled point touches one of
    its link's collision shapes in pybullet (signed distance ~0; primitives of a link
    overlap, so a point on one may be inside another)."""
    rng = np.random.default_rng(1)
    q = rng.uniform(robot.lower, robot.upper) * 0.5
    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(URDF_PATH), useFixedBase=True, physicsClientId=cid)
        infos = [pb.getJointInfo(body, j, physicsClientId=cid)
                 for j in range(pb.getNumJoints(body, physicsClientId=cid))]
        names = {info[1].decode(): j for j, info in enumerate(infos)}
        index = {info[12].decode(): j for j, info in enumerate(infos)} | {robot.root: -1}
        for i, n in enumerate(robot.joint_names):
            pb.resetJointState(body, names[n], q[i], physicsClientId=cid)
        probe_r = 1e-3
        col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=probe_r, physicsClientId=cid)
        probe = pb.createMultiBody(0, col, -1, [5, 5, 5], physicsClientId=cid)
        poses = robot.link_poses(q)
        worst = 0.0
        for link, local in sample_links(collision_geometry(URDF_PATH), 0.05, seed=2).items():
            pts = transform_points(poses[link], local[:: max(1, len(local) // 10)])
            for p in pts:
                pb.resetBasePositionAndOrientation(probe, p.tolist(), [0, 0, 0, 1],
                                                   physicsClientId=cid)
                cps = pb.getClosestPoints(body, probe, 0.05, linkIndexA=index[link],
                                          physicsClientId=cid)
                worst = max(worst, min(abs(c[8] + probe_r) for c in cps))
        assert worst < 2e-3
    finally:
        pb.disconnect(cid)


@pytest.mark.parametrize("method,caps", [(m, False) for m in METHODS] + [("cylinders", True)])
def test_needed_radius_is_the_boundary(method: str, caps: bool) -> None:
    """At the needed radius (±0.1%) the shapes just contain / just miss the point."""
    rng = np.random.default_rng(3)
    p1, p2 = np.array([0.0, 0.0, 1.0]), np.array([0.3, 0.1, 1.1])
    x = rng.uniform([-0.1, -0.15, 0.85], [0.4, 0.25, 1.25], (300, 3))
    r = needed_radius(method, x, p1, p2, 5, caps)
    fin = np.isfinite(r) & (r > 1e-3)
    assert fin.sum() > 100
    for i in np.flatnonzero(fin)[:60]:
        for scale, inside in ((1.001, True), (0.999, False)):
            segs = LinkSegments(("s",), ("l",), np.ones(1, np.uint16), np.array([[p1, p2]]),
                                np.array([r[i] * scale]))
            got = owner_segment(build_shapes(method, segs, 5, caps), x[i][None])[0] >= 0
            assert bool(got) is inside


def test_default_radii_cover_the_stand_in(robot) -> None:
    rng = np.random.default_rng(4)
    qs = [np.zeros(robot.n)] + [rng.uniform(robot.lower, robot.upper) for _ in range(3)]
    links_with_geometry = {p.link for p in collision_geometry(URDF_PATH)}
    for method in ("spheres", "ellipsoids"):
        cov = coverage(RobotFilter(robot, method), qs, spacing=0.02)
        assert {c.link for c in cov} == links_with_geometry
        assert all(c.needed_any <= 0.0 and c.covered == 1.0 for c in cov), method
    ell = {c.link: c for c in coverage(RobotFilter(robot, "ellipsoids"), qs, spacing=0.02)}
    assert ell["arm_left_link_1_s"].needed_own > 0  # housing covered only by a neighbour
    cyl = coverage(RobotFilter(robot, "cylinders"), qs, spacing=0.02)
    assert any(np.isinf(c.needed_any) for c in cyl)
    assert min(c.covered for c in cyl) < 0.9  # the target sphere past the tool tip
    capped = coverage(RobotFilter(robot, "cylinders", cylinder_caps=True), qs, spacing=0.02)
    assert np.mean([c.covered for c in capped]) > np.mean([c.covered for c in cyl])
