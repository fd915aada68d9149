"""The three bounding-shape methods: equations, containment of the links, boundaries."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.errors import InputError
from hri_tools.filtering import (
    METHODS,
    FilterError,
    LinkSegments,
    RobotFilter,
    build_shapes,
    padded_segments,
)
from hri_tools.filtering.ellipsoids import semi_axes
from hri_tools.filtering.reference import owner_segment
from hri_tools.filtering.spheres import sphere_radius


def _one(p1=(0.0, 0.0, 1.0), p2=(0.3, 0.0, 1.0), r=0.05) -> LinkSegments:
    return LinkSegments(("s",), ("base_link",), np.array([1], np.uint16),
                        np.array([[p1, p2]], dtype=float), np.array([r]))


def _perp(d: np.ndarray) -> np.ndarray:
    n = np.cross(d, [0.3, 0.5, 0.81])
    return n / np.linalg.norm(n)


def test_sphere_centres_and_radius_eqs_4_13_4_14() -> None:
    segs = _one(r=0.05)
    s = build_shapes("spheres", segs, lam=5)
    assert s.n_shapes == 6  # n_p = ℓ/d + 1 (4.13)
    np.testing.assert_allclose(s.centres[0], [0, 0, 1])
    np.testing.assert_allclose(s.centres[-1], [0.3, 0, 1])
    np.testing.assert_allclose(np.diff(s.centres[:, 0]), 0.06)
    np.testing.assert_allclose(s.radii, np.sqrt(0.03**2 + 0.05**2))  # (4.14)
    np.testing.assert_allclose(sphere_radius(np.array([1.0]), np.array([0.0]), 4), [0.125])


def test_ellipse_passes_through_cylinder_corner() -> None:
    rng = np.random.default_rng(0)
    r = rng.uniform(0.01, 0.3, 50)
    ell = rng.uniform(0.0, 1.0, 50)
    lam = 5
    a, b = semi_axes(ell, r, lam)
    d = ell / lam
    np.testing.assert_allclose((d / 2) ** 2 / a**2 + r**2 / b**2, 1.0)  # (4.20)-(4.23)
    assert np.all(a >= d / 2) and np.all(b >= r - 1e-15) and np.all(a >= b - 1e-15)


def test_ellipsoid_frames_and_centres() -> None:
    segs = _one(p1=(0.1, 0.2, 0.3), p2=(0.4, -0.1, 0.7))
    e = build_shapes("ellipsoids", segs, lam=4)
    assert e.n_shapes == 4
    u = (segs.ends[0, 1] - segs.ends[0, 0]) / segs.lengths[0]
    for R in e.frames:
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(R[:, 0], u)
        assert np.linalg.det(R) > 0
    np.testing.assert_allclose(e.centres[0], segs.ends[0, 0] + u * segs.lengths[0] / 8)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("lam", [1, 3, 5])
def test_shapes_contain_their_link_cylinders(robot, method: str, lam: int) -> None:
    """Points on the axis and on the link cylinder (radius r, 0 < λ < 1) are inside."""
    rng = np.random.default_rng(lam)
    for _ in range(3):
        q = rng.uniform(robot.lower, robot.upper)
        segs = padded_segments(robot, q, padding=0.01)
        shapes = build_shapes(method, segs, lam)
        for k, ((p1, p2), r) in enumerate(zip(segs.ends, segs.radii, strict=True)):
            d = p2 - p1
            t = rng.uniform(0.001, 0.999, 200)
            n = _perp(d)
            m = np.cross(d / np.linalg.norm(d), n)
            phi = rng.uniform(0, 2 * np.pi, 200)
            rho = np.where(np.arange(200) < 100, 0.0, r * (1 - 1e-6))
            pts = p1 + t[:, None] * d + rho[:, None] * (np.cos(phi)[:, None] * n
                                                         + np.sin(phi)[:, None] * m)
            own = np.zeros(200, dtype=bool)
            for s in np.flatnonzero(shapes.segment == k):
                own |= shapes.contains(pts, s)
            assert own.all(), f"{method} λ={lam}: {segs.names[k]} not covered"


@pytest.mark.parametrize("method", ["spheres", "ellipsoids"])
def test_spheres_and_ellipsoids_cover_the_joint_ends(robot, method: str) -> None:
    segs = padded_segments(robot, np.zeros(robot.n))
    shapes = build_shapes(method, segs, 5)
    ends = segs.ends.reshape(-1, 3)
    assert (owner_segment(shapes, ends) >= 0).all()


def test_boundaries_of_each_method() -> None:
    """Just inside the shape surface is removed; just outside is kept."""
    segs = _one(r=0.05)
    p1, p2 = segs.ends[0]
    u = (p2 - p1) / np.linalg.norm(p2 - p1)
    n = _perp(p2 - p1)
    eps = 1e-7
    s = build_shapes("spheres", segs, 5)
    c, rs = s.centres[2], s.radii[2]
    # perpendicular at a centre: the sphere surface is at r_s from the axis
    for off, inside in ((rs - eps, True), (rs + eps, False)):
        assert bool(owner_segment(s, (c + off * n)[None])[0] >= 0) is inside
    c = build_shapes("cylinders", segs, 5)
    mid = 0.5 * (p1 + p2)
    for pt, inside in ((mid + (0.05 - eps) * n, True), (mid + (0.05 + eps) * n, False),
                       (p2 + 1e-3 * u, False), (p1 - 1e-3 * u, False), (p1 + 1e-3 * u, True)):
        assert bool(owner_segment(c, pt[None])[0] >= 0) is inside
    capped = build_shapes("cylinders", segs, 5, cylinder_caps=True)
    assert owner_segment(capped, (p2 + 0.049 * u)[None])[0] == 0
    assert owner_segment(capped, (p2 + 0.051 * u)[None])[0] == -1
    e = build_shapes("ellipsoids", segs, 5)
    ce, a, b = e.centres[2], e.a[2], e.b[2]
    for pt, inside in ((ce + (b - eps) * n, True), (ce + (b + eps) * n, False)):
        assert bool(owner_segment(e, pt[None])[0] >= 0) is inside
    e1 = build_shapes("ellipsoids", segs, 1)
    ce, a = e1.centres[0], e1.a[0]
    for pt, inside in ((ce + (a - eps) * u, True), (ce + (a + eps) * u, False)):
        assert bool(owner_segment(e1, pt[None])[0] >= 0) is inside


def test_padding_global_and_per_link(robot) -> None:
    q = np.zeros(robot.n)
    base = padded_segments(robot, q)
    f = RobotFilter(robot, padding=0.02,
                    padding_per_link={"arm_left_link_2_l": 0.01, "base_link": 0.03})
    segs = f.segments(q)
    extra = np.full(len(base), 0.02)
    extra[base.names.index("arm_left_link_2_l")] += 0.01
    extra[base.names.index("pedestal")] += 0.03  # by link name
    np.testing.assert_allclose(segs.radii, base.radii + extra)
    np.testing.assert_allclose(base.radii[base.names.index("torso")], 0.15)


@pytest.mark.parametrize("kwargs", [
    {"padding_per_link": {"no_such_link": 0.01}},
    {"padding_per_link": {"torso": -0.01}},
    {"padding": -0.1},
    {"method": "boxes"},
    {"lam": 0},
    {"reach_margin": -1.0},
])
def test_bad_parameters_raise(robot, kwargs: dict) -> None:
    with pytest.raises(FilterError) as exc:
        RobotFilter(robot, **kwargs)
    assert isinstance(exc.value, InputError)


def test_every_joint_moves_some_shape(robot) -> None:
    """All 15 joints (waist, both arms) move the filter's shapes, except the T joints,
    which spin the tool segment about its own axis."""
    f = RobotFilter(robot)
    q0 = np.full(robot.n, 0.2)
    s0 = f.shapes(q0).centres
    for i, name in enumerate(robot.joint_names):
        q = q0.copy()
        q[i] += 0.3
        moved = np.abs(f.shapes(q).centres - s0).max()
        assert bool(moved > 1e-3) is (not name.endswith("joint_7_t")), name
