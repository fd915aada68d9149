"""Link geometry sampling (primitives and meshes), and whether the default radii cover
the stand-in and fitted shapes cover a mesh robot (the Panda from pybullet_data)."""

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
        else:
            assert p.kind == "cylinder"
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


def test_capsule_and_mesh_samples_lie_on_their_surface(tmp_path) -> None:
    """A capsule's samples are at distance r from its axis segment; a mesh file's
    samples (scaled, placed by the origin) lie on trimesh's placed mesh."""
    import trimesh

    trimesh.creation.box(extents=(0.1, 0.2, 0.3)).export(tmp_path / "b.stl")
    urdf = tmp_path / "r.urdf"
    urdf.write_text("""<robot name="r">
      <link name="pill"><collision><origin xyz="0 0 0.1" rpy="0.3 0 0"/>
        <geometry><capsule radius="0.04" length="0.2"/></geometry></collision></link>
      <link name="box"><collision><origin xyz="0.5 0 0"/>
        <geometry><mesh filename="b.stl" scale="2 1 1"/></geometry></collision></link>
      </robot>""")
    pill, box = collision_geometry(urdf)
    rng = np.random.default_rng(5)
    local = transform_points(invert(pill.origin), sample_surface(pill, 2000, rng))
    z = np.clip(local[:, 2], -0.1, 0.1)
    assert np.linalg.norm(local - np.stack([0 * z, 0 * z, z], axis=1), axis=1) == \
        pytest.approx(0.04, abs=1e-12)
    assert 0.3 < np.mean(np.abs(local[:, 2]) < 0.1) < 0.9  # side and caps both sampled
    pts = sample_surface(box, 2000, rng) - [0.5, 0.0, 0.0]  # STL: float32 vertices
    assert np.all(np.abs(pts) <= np.array([0.1, 0.1, 0.15]) + 1e-7)
    assert np.all(np.isclose(np.abs(pts), [0.1, 0.1, 0.15], atol=1e-7).any(axis=1))
    assert set(sample_links([pill, box], 0.02, seed=1)) == {"pill", "box"}


def test_coverage_on_a_mesh_robot_with_fitted_shapes() -> None:
    """The Panda's links are meshes: coverage samples them, and the segments that
    ``hri robot shapes`` fits hold every sample with each method (own segments need no
    padding)."""
    import os

    import pybullet_data

    from hri_tools import config as cfg
    from hri_tools.robot import load_robot, load_urdf
    from hri_tools.robot.profile import profile_dict
    from hri_tools.robot.shape_fit import fit_robot

    path = os.path.join(pybullet_data.getDataPath(), "franka_panda/panda.urdf")
    geoms = collision_geometry(path)
    assert {g.kind for g in geoms} == {"mesh"}
    c = cfg.from_dict({"robot": profile_dict(fit_robot(path), load_urdf(path))})
    model = load_robot(c.robot)
    q = np.zeros(model.n)
    for method, caps in [(m, False) for m in METHODS] + [("cylinders", True)]:
        filt = RobotFilter(model, method, 5, table=c.robot.segments, cylinder_caps=caps,
                           padding=1e-4)
        cov = coverage(filt, [q], spacing=0.02)
        assert {r.link for r in cov} == {g.link for g in geoms}
        assert all(r.needed_own <= 0.0 and r.covered == 1.0 for r in cov), \
            (method, [(r.link, r.needed_own) for r in cov if r.needed_own > 0])


def test_reach_bounds_include_prismatic_travel() -> None:
    """reach.py (kept here beside the other Panda check): a slider on the root moves its
    child 0.04 m, so the child's bound is its q = 0 distance plus 0.04; on the Panda
    (fingers slide 0.04 m), FK over random configurations with the fingers often at
    their limit never places a link origin past its bound."""
    import os

    import pybullet_data

    from hri_tools.filtering.reach import reach_bounds
    from hri_tools.robot import RobotModel, load_urdf, parse_urdf

    slider = RobotModel(parse_urdf("""<robot name="s"><link name="a"/><link name="b"/>
      <joint name="j" type="prismatic"><parent link="a"/><child link="b"/>
        <origin xyz="0.1 0 0"/><axis xyz="1 0 0"/><limit lower="-0.01" upper="0.04"/>
      </joint></robot>"""))
    assert reach_bounds(slider, np.zeros(3))["b"] == pytest.approx(0.14, abs=1e-12)
    model = RobotModel(load_urdf(os.path.join(pybullet_data.getDataPath(),
                                              "franka_panda/panda.urdf")))
    c = np.array([0.0, 0.0, 0.3])
    bound = reach_bounds(model, c)
    prismatic = np.array([j.type == "prismatic" for j in model.joints])
    assert prismatic.sum() == 2
    rng = np.random.default_rng(6)
    lo, hi = np.maximum(model.lower, -np.pi), np.minimum(model.upper, np.pi)
    for _ in range(300):
        q = rng.uniform(lo, hi)
        q[prismatic] = hi[prismatic]
        poses = model.link_poses(q)
        for link, b in bound.items():
            assert np.linalg.norm(poses[link][:3, 3] - c) <= b + 1e-9, link
