"""GJK between convex primitives: against closed forms, brute force and pybullet."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hri_tools.geometry import convex_distance as cd
from hri_tools.sim._bullet import Bullet

NO_VERTS = np.zeros((1, 3))


def _pose(rng: np.random.Generator, spread: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    return Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3) * spread


def _distance(a: tuple, b: tuple, verts: np.ndarray = NO_VERTS, ranges=(0, 0, 0, 0)):
    """(d, overlap, on_a, on_b) of a = (kind, params, radius, R, t) and b likewise."""
    on_a, on_b = np.empty(3), np.empty(3)
    d, over = cd.primitive_distance(a[0], np.asarray(a[1], float), a[2], a[3], a[4], b[0],
                                    np.asarray(b[1], float), b[2], b[3], b[4], verts, *ranges,
                                    np.inf, on_a, on_b, cd.workspace())
    return d, over, on_a, on_b


def test_point_to_box_and_cylinder_match_their_closed_forms():
    rng = np.random.default_rng(11)
    e = np.array([0.1, 0.2, 0.3])
    checked = 0
    for _ in range(500):
        R, t = _pose(rng)
        p = rng.normal(size=3) * 0.4
        d, over, on_box, on_p = _distance((cd.BOX, e, 0.0, R, t),
                                          (cd.POINT, [0, 0, 0], 0.05, np.eye(3), p))
        local = R.T @ (p - t)
        exact = np.linalg.norm(local - np.clip(local, -e, e)) - 0.05
        if over:  # the centre inside the box: no depth from GJK
            assert np.all(np.abs(local) <= e + 1e-9)
            continue
        assert d == pytest.approx(exact, abs=1e-12)
        np.testing.assert_allclose(on_box, R @ np.clip(local, -e, e) + t, atol=1e-12)
        assert np.linalg.norm(on_p - on_box) == pytest.approx(max(d, -d), abs=1e-12)
        # cylinder r 0.1, half height 0.2
        dc, over_c, on_c, _ = _distance((cd.CYLINDER, [0.1, 0.2, 0], 0.0, R, t),
                                        (cd.POINT, [0, 0, 0], 0.0, np.eye(3), p))
        rho = np.hypot(local[0], local[1])
        exact_c = np.hypot(max(rho - 0.1, 0.0), max(abs(local[2]) - 0.2, 0.0))
        if exact_c > 1e-6:
            assert not over_c
            assert dc == pytest.approx(exact_c, abs=1e-9)
            scale = min(1.0, 0.1 / rho) if rho > 0 else 0.0
            nearest = np.array([local[0] * scale, local[1] * scale,
                                np.clip(local[2], -0.2, 0.2)])
            np.testing.assert_allclose(on_c, R @ nearest + t, atol=1e-6)
        checked += 1
    assert checked > 300


def test_segment_distance_is_a_lower_bound_of_sampled_points_and_reached():
    """Capsule cores: GJK's distance ≤ the best of 2001 samples, within their spacing."""
    rng = np.random.default_rng(12)
    for _ in range(100):
        (Ra, ta), (Rb, tb) = _pose(rng), _pose(rng)
        d, over, on_a, on_b = _distance((cd.SEGMENT, [0.2, 0, 0], 0.03, Ra, ta),
                                        (cd.SEGMENT, [0.3, 0, 0], 0.02, Rb, tb))
        s = np.linspace(-0.2, 0.2, 2001)
        A = ta + np.outer(s, Ra[:, 2])
        lam = np.clip((A - tb) @ Rb[:, 2], -0.3, 0.3)
        sampled = np.min(np.linalg.norm(A - (tb + lam[:, None] * Rb[:, 2]), axis=1)) - 0.05
        if over:
            assert sampled < 1e-3
            continue
        assert d <= sampled + 1e-12
        assert sampled - d < 1e-6
        assert np.linalg.norm(on_b - on_a) == pytest.approx(abs(d), abs=1e-9)


def test_hull_of_a_box_equals_the_box():
    rng = np.random.default_rng(13)
    e = np.array([0.05, 0.1, 0.15])
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * e
    verts = np.vstack([NO_VERTS, corners])
    for _ in range(200):
        (Ra, ta), (Rb, tb) = _pose(rng), _pose(rng, 0.5)
        other = (cd.CYLINDER, [0.04, 0.1, 0], 0.0, Rb, tb)
        box = _distance((cd.BOX, e, 0.0, Ra, ta), other)
        hull = _distance((cd.HULL, [0, 0, 0], 0.0, Ra, ta), other, verts, (1, 8, 0, 0))
        assert box[1] == hull[1]
        if not box[1]:
            assert hull[0] == pytest.approx(box[0], abs=1e-9)


def test_overlapping_cores_are_flagged_not_given_a_depth():
    R = np.eye(3)
    d, over, _, _ = _distance((cd.BOX, [0.1, 0.1, 0.1], 0.0, R, np.zeros(3)),
                              (cd.CYLINDER, [0.05, 0.2, 0], 0.0, R, np.array([0.12, 0, 0])))
    assert over and d == 0.0
    # a sphere whose centre stays outside: exact depth, negative
    d, over, on_box, on_s = _distance((cd.BOX, [0.1, 0.1, 0.1], 0.0, R, np.zeros(3)),
                                      (cd.POINT, [0, 0, 0], 0.05, R, np.array([0.13, 0, 0])))
    assert not over and d == pytest.approx(-0.02, abs=1e-12)
    np.testing.assert_allclose(on_box, [0.1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(on_s, [0.08, 0, 0], atol=1e-12)


def test_stop_above_returns_a_lower_bound_above_it():
    R = np.eye(3)
    args = (cd.BOX, np.array([0.1, 0.1, 0.1]), 0.0, R, np.zeros(3), cd.CYLINDER,
            np.array([0.05, 0.2, 0.0]), 0.0, R, np.array([1.0, 0.3, 0]), NO_VERTS, 0, 0, 0, 0)
    full, _ = cd.primitive_distance(*args, np.inf, np.empty(3), np.empty(3), cd.workspace())
    early, _ = cd.primitive_distance(*args, 0.2, np.empty(3), np.empty(3), cd.workspace())
    assert 0.2 < early <= full + 1e-12


# --------------------------------------------------------------------- pybullet
#: Bullet's collision margin on boxes and cylinders (m): their edges are rounded by it
MARGIN = 0.001


def _bullet_body(b: Bullet, kind: str, size: dict, R: np.ndarray, t: np.ndarray) -> int:
    p = b.p
    geom = {"box": p.GEOM_BOX, "cylinder": p.GEOM_CYLINDER, "capsule": p.GEOM_CAPSULE,
            "sphere": p.GEOM_SPHERE}[kind]
    col = b.call("createCollisionShape", geom, **size)
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return b.call("createMultiBody", baseMass=0.0, baseCollisionShapeIndex=col,
                  basePosition=t.tolist(), baseOrientation=[x, y, z, w])


def _feature(kind: int, params: np.ndarray, R: np.ndarray, t: np.ndarray,
             point: np.ndarray) -> str:
    """``face`` when the closest point of a box/cylinder lies on one face (or the
    cylinder's side or cap), ``edge`` on an edge, rim or corner."""
    local = R.T @ (point - t)
    if kind == cd.BOX:
        on = np.sum(np.abs(np.abs(local) - params) < 1e-7)
        return "face" if on <= 1 else "edge"
    rho = np.hypot(local[0], local[1])
    on = int(abs(rho - params[0]) < 1e-7) + int(abs(abs(local[2]) - params[1]) < 1e-7)
    return "face" if on <= 1 else "edge"


@pytest.mark.parametrize("shape", ["box", "cylinder"])
def test_against_pybullet_exact_on_faces_within_the_margin_at_edges(shape):
    """Random poses of a box or cylinder against a sphere, capsule or box (seed 14):
    where both closest features are faces/sides, pybullet agrees to 1e-6 m; at an
    edge, rim or corner its margin-rounded shapes are farther, by at most
    (√3 − 1) × (the two margins)."""
    rng = np.random.default_rng(14)
    b = Bullet()
    if shape == "box":
        e = np.array([0.08, 0.12, 0.2])
        a_prim, a_size = (cd.BOX, e), {"halfExtents": e.tolist()}
    else:
        e = np.array([0.06, 0.15, 0.0])
        a_prim, a_size = (cd.CYLINDER, e), {"radius": 0.06, "height": 0.3}
    others = [("sphere", (cd.POINT, np.zeros(3), 0.05), {"radius": 0.05}),
              ("capsule", (cd.SEGMENT, np.array([0.1, 0, 0]), 0.04),
               {"radius": 0.04, "height": 0.2}),
              ("box", (cd.BOX, np.array([0.05, 0.07, 0.09]), 0.0),
               {"halfExtents": [0.05, 0.07, 0.09]})]
    counts = {"face": 0, "edge": 0}
    edge_excess = 0.0
    try:
        for trial in range(240):
            name, prim, size = others[trial % 3]
            (Ra, ta), (Rb, tb) = _pose(rng, 0.0), _pose(rng, 0.0)
            tb = rng.normal(size=3)
            tb *= rng.uniform(0.35, 0.8) / np.linalg.norm(tb)
            d, over, on_a, on_b = _distance((a_prim[0], a_prim[1], 0.0, Ra, ta),
                                            (prim[0], prim[1], prim[2], Rb, tb))
            assert not over and d > 0
            ba = _bullet_body(b, shape, a_size, Ra, ta)
            bb = _bullet_body(b, name, size, Rb, tb)
            ref = b.call("getClosestPoints", ba, bb, 5.0)[0]
            b.call("removeBody", ba)
            b.call("removeBody", bb)
            feat = _feature(a_prim[0], a_prim[1], Ra, ta, on_a)
            if name == "box" and _feature(cd.BOX, prim[1], Rb, tb, on_b) == "edge":
                feat = "edge"
            counts[feat] += 1
            if feat == "face":
                assert ref[8] == pytest.approx(d, abs=1e-6), (trial, name)
                # pybullet's GJK stops with its points up to ~0.6 mm off along a face
                # (its distance within 1e-6 m): ours are checked by closed forms above
                np.testing.assert_allclose(ref[5], on_a, atol=1e-3 if name == "sphere"
                                           else 2e-3)
            else:
                assert -1e-6 <= ref[8] - d <= (np.sqrt(3) - 1) * 2 * MARGIN + 1e-6, trial
                edge_excess = max(edge_excess, ref[8] - d)
    finally:
        b.close()
    assert counts["face"] >= 20 and counts["edge"] >= 20, counts
    assert edge_excess > 1e-4  # the margin shows at edges: the exact shape is the truth
