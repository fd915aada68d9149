"""``hri robot shapes``: cylinders fitted to URDF link geometry (hri_tools.robot.shape_fit).

References: pybullet's own reading of the URDFs (its ray hits on the collision shapes,
its link frames), closed forms for primitives, and trimesh-written mesh files.
"""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.robot.shape_fit import Cylinder, enclosing_circle, fit_robot, inside, union_volume

#: pybullet's collision margin: its ray hits lie up to this far outside a mesh's hull (m).
BULLET_MARGIN = 0.0025


def _bullet(path: str):
    from hri_tools.sim._bullet import Bullet, quiet

    b = Bullet()
    with quiet():
        body = b.call("loadURDF", path, useFixedBase=True)
    return b, body


def _link_frames(b, body) -> dict[str, np.ndarray]:
    """URDF frame (4×4, world) of every link as pybullet places it."""
    from hri_tools.geometry.transforms import homogeneous, invert

    p = b.p
    out = {}
    pos, orn = b.call("getBasePositionAndOrientation", body)
    info = b.call("getDynamicsInfo", body, -1)
    T_wi = homogeneous(np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3), pos)
    T_li = homogeneous(np.array(p.getMatrixFromQuaternion(info[4])).reshape(3, 3), info[3])
    out[b.call("getBodyInfo", body)[0].decode()] = T_wi @ invert(T_li)
    for i in range(b.call("getNumJoints", body)):
        name = b.call("getJointInfo", body, i)[12].decode()
        st = b.call("getLinkState", body, i, computeForwardKinematics=True)
        out[name] = homogeneous(np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3), st[4])
    return out


def _grown(c: Cylinder, m: float) -> Cylinder:
    u = (c.b - c.a) / np.linalg.norm(c.b - c.a)
    return Cylinder(c.a - m * u, c.b + m * u, c.radius + m)


@pytest.mark.parametrize("name", ["panda", "iiwa", "xarm6"])
def test_fitted_shapes_cover_every_link(name, fitted):
    """≥ 99.5 % of each link's surface samples inside its cylinders, and of pybullet's
    ray hits on that link's collision shape (within its collision margin)."""
    path, _, fit = fitted(name)
    b, body = _bullet(path)
    frames = _link_frames(b, body)
    index = {b.call("getJointInfo", body, i)[12].decode(): i
             for i in range(b.call("getNumJoints", body))}
    with_geometry = {ln for ln in frames
                     if b.call("getCollisionShapeData", body, index.get(ln, -1))}
    assert {lf.link for lf in fit.links} == with_geometry
    rng = np.random.default_rng(7)
    for lf in fit.links:
        assert lf.coverage >= 0.995, (lf.link, lf.coverage)
        assert lf.samples >= 2000
        T = frames[lf.link]
        centre = np.mean([T[:3, :3] @ (c.a + c.b) / 2 + T[:3, 3] for c in lf.cylinders], axis=0)
        d = rng.standard_normal((1500, 3))
        d /= np.linalg.norm(d, axis=1)[:, None]
        spread = 0.5 * max(c.radius for c in lf.cylinders)
        aim = centre + spread * rng.standard_normal((1500, 3))
        hits = b.call("rayTestBatch", (aim + d).tolist(), aim.tolist())
        li = index.get(lf.link, -1)
        pts = np.array([h[3] for h in hits if h[0] == body and h[1] == li])
        assert len(pts) > 50, lf.link
        local = (pts - T[:3, 3]) @ T[:3, :3]
        grown = [_grown(c, BULLET_MARGIN) for c in lf.cylinders]
        assert inside(local, grown).mean() >= 0.995, lf.link
    b.close()


@pytest.mark.parametrize("name", ["panda", "iiwa", "xarm6"])
def test_volume_ratio_is_reported_and_consistent(name, fitted):
    """The cylinders hold the hull (ratio ≥ 1 up to Monte Carlo error) and a single
    cylinder's Monte Carlo volume matches π r² ℓ."""
    _, _, fit = fitted(name)
    for lf in fit.links:
        assert np.isfinite(lf.volume_ratio) and 0.98 <= lf.volume_ratio < 3.0, lf
        exact = sum(c.volume for c in lf.cylinders)
        assert lf.shapes_volume <= exact * 1.02
        if len(lf.cylinders) == 1:
            assert lf.shapes_volume == pytest.approx(exact, rel=0.02)


def test_enclosing_circle_is_smallest():
    """Welzl's circle holds every point and no nudged centre does better (brute force)."""
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 7, 200):
        P = rng.standard_normal((n, 2))
        c, r = enclosing_circle(P)
        assert np.all(np.linalg.norm(P - c, axis=1) <= r + 1e-12)
        nudged = c + 0.01 * rng.standard_normal((500, 2))
        best = np.min(np.max(np.linalg.norm(P[None] - nudged[:, None], axis=2), axis=1))
        assert best >= r - 1e-12


def test_union_volume_of_two_overlapping_cylinders():
    """Two coaxial cylinders overlapping by half: the union is 1.5 × one (closed form)."""
    a = Cylinder(np.zeros(3), np.array([0.0, 0.0, 0.2]), 0.05)
    b = Cylinder(np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, 0.3]), 0.05)
    v = union_volume([a, b], 200_000, np.random.default_rng(0))
    assert v == pytest.approx(1.5 * a.volume, rel=0.01)


PRIMITIVES = """<robot name="prims">
  <link name="base"><collision><origin xyz="0 0 0.2"/>
    <geometry><box size="0.1 0.1 0.4"/></geometry></collision></link>
  <link name="ball"><collision><origin xyz="0.3 0 0"/>
    <geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="tube"><collision><origin xyz="0 0 0.1" rpy="1.5707963267948966 0 0"/>
    <geometry><cylinder radius="0.05" length="0.3"/></geometry></collision></link>
  <link name="pill"><collision>
    <geometry><capsule radius="0.04" length="0.2"/></geometry></collision></link>
  <link name="empty"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="ball"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
  <joint name="j2" type="revolute"><parent link="ball"/><child link="tube"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-1" upper="1"/></joint>
  <joint name="j3" type="fixed"><parent link="tube"/><child link="pill"/></joint>
  <joint name="j4" type="fixed"><parent link="pill"/><child link="empty"/></joint>
</robot>
"""


def test_primitives_against_closed_forms(tmp_path):
    """Box in its circumscribed cylinder (ratio π/2), sphere (3/2), cylinder (≈ 1, axis
    turned by the origin's rpy onto y), capsule (its length plus both caps)."""
    path = tmp_path / "prims.urdf"
    path.write_text(PRIMITIVES)
    fit = fit_robot(path)
    by = {lf.link: lf for lf in fit.links}
    assert fit.skipped == ("empty",)
    (box,) = by["base"].cylinders
    assert box.radius == pytest.approx(0.05 * np.sqrt(2), abs=1e-5)
    assert sorted([box.a[2], box.b[2]]) == pytest.approx([0.0, 0.4], abs=1e-5)
    assert by["base"].volume_ratio == pytest.approx(np.pi / 2, rel=0.02)
    (ball,) = by["ball"].cylinders
    assert ball.radius == pytest.approx(0.05, rel=0.005) and ball.radius >= 0.05
    assert (ball.a + ball.b) / 2 == pytest.approx([0.3, 0, 0], abs=1e-4)
    assert by["ball"].volume_ratio == pytest.approx(1.5, rel=0.03)
    (tube,) = by["tube"].cylinders
    axis = (tube.b - tube.a) / np.linalg.norm(tube.b - tube.a)
    assert abs(axis[1]) == pytest.approx(1.0, abs=1e-6)
    assert np.linalg.norm(tube.b - tube.a) == pytest.approx(0.3, abs=1e-5)
    assert 0.05 <= tube.radius <= 0.05 * 1.003
    assert (tube.a + tube.b) / 2 == pytest.approx([0, 0, 0.1], abs=1e-5)
    assert by["tube"].volume_ratio == pytest.approx(1.0, abs=0.02)
    (pill,) = by["pill"].cylinders
    assert np.linalg.norm(pill.b - pill.a) == pytest.approx(0.28, rel=0.005)
    for lf in fit.links:
        assert lf.coverage == 1.0


def test_mesh_package_path_scale_and_visual_fallback(tmp_path):
    """``package://`` and relative mesh paths are found, ``scale`` applies per axis, and
    a link without collision geometry is fitted to its visual geometry."""
    import trimesh

    meshes = tmp_path / "pkg" / "meshes"
    meshes.mkdir(parents=True)
    trimesh.creation.box(extents=(0.1, 0.2, 0.3)).export(meshes / "b.stl")
    urdf = tmp_path / "pkg" / "urdf" / "r.urdf"
    urdf.parent.mkdir()
    urdf.write_text("""<robot name="r">
      <link name="a"><collision><geometry><mesh filename="../meshes/b.stl"/></geometry>
        </collision></link>
      <link name="b"><visual><geometry>
        <mesh filename="package://pkg/meshes/b.stl" scale="2 1 1"/></geometry></visual></link>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint></robot>""")
    fit = fit_robot(urdf, max_parts=1)
    a, b = fit.links
    assert (a.source, b.source) == ("collision", "visual")
    # of the three axis-aligned circumscribed cylinders, the least capsule volume
    # π r² (ℓ + 4r/3) (closed form): along z for both (a: 0.0176 m³ against 0.0323 along
    # y and 0.0347 along x; b, 2× wider in x: 0.0307 against 0.0449)
    assert a.cylinders[0].radius == pytest.approx(np.hypot(0.05, 0.1), abs=1e-5)
    assert np.linalg.norm(a.cylinders[0].b - a.cylinders[0].a) == pytest.approx(0.3, abs=1e-5)
    assert b.cylinders[0].radius == pytest.approx(np.hypot(0.1, 0.1), abs=1e-5)
    assert np.linalg.norm(b.cylinders[0].b - b.cylinders[0].a) == pytest.approx(0.3, abs=1e-5)


def test_output_is_deterministic(fitted, tmp_path):
    """An ``hri robot shapes -o --json`` process (the command's one real subprocess
    test) writes the same bytes as the profile written from this process's own fit of
    the same URDF: two fits in two interpreters agree byte for byte. (It ran two
    processes side by side and compared each with this fit: the second repeated the
    same comparison at the cost of a second start-up and fit.)"""
    import json
    import subprocess
    import sys
    from pathlib import Path

    from hri_tools.robot.profile import profile_yaml

    path, desc, fit = fitted("xarm6")
    hri_exe = Path(sys.executable).with_name("hri")
    out = tmp_path / "xarm.yaml"
    run = subprocess.run([str(hri_exe), "robot", "shapes", path, "-o", str(out), "--json"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert [row["link"] for row in data["links"]] == [lf.link for lf in fit.links]
    assert all(row["coverage"] >= 0.995 for row in data["links"])
    assert out.read_bytes() == profile_yaml(fit, desc,
                                            "hri robot shapes xarm6_robot.urdf").encode()


def _segments(hri, urdf, *options) -> list[dict]:
    import json

    code, out, err = hri("robot", "shapes", urdf, "--json", *options)
    assert code == 0, err
    data = json.loads(out)
    assert all(row["coverage"] == 1.0 for row in data["links"])
    return data["segments"]


def test_padding_grows_radius_and_both_ends(tmp_path, hri):
    """``--padding M``: every radius is M larger and both ends M further out along the
    axis, to the output's rounding (a few µm)."""
    urdf = tmp_path / "prims.urdf"
    urdf.write_text(PRIMITIVES)
    plain, padded = _segments(hri, urdf), _segments(hri, urdf, "--padding", "0.02")
    assert [s["segment"] for s in plain] == [s["segment"] for s in padded]
    for s0, s1 in zip(plain, padded, strict=True):
        a0, b0, a1, b1 = (np.array(s[k]) for s in (s0, s1) for k in ("offset", "end_offset"))
        u = (b0 - a0) / np.linalg.norm(b0 - a0)
        assert s1["radius"] == pytest.approx(s0["radius"] + 0.02, abs=5e-6), s0["segment"]
        assert a1 == pytest.approx(a0 - 0.02 * u, abs=5e-6), s0["segment"]
        assert b1 == pytest.approx(b0 + 0.02 * u, abs=5e-6), s0["segment"]


ELL = """<robot name="ell">
  <link name="l"><collision><origin xyz="0.2 0 0"/>
      <geometry><box size="0.4 0.05 0.05"/></geometry></collision>
    <collision><origin xyz="0.4 0 0.2"/>
      <geometry><box size="0.05 0.05 0.4"/></geometry></collision></link>
</robot>
"""


def test_max_per_link_and_min_gain(tmp_path, hri):
    """An L-shaped link: two cylinders by default (one around the L would be ~4× the
    volume); one with ``--max-per-link 1`` or a ``--min-gain`` no cut reaches."""
    urdf = tmp_path / "ell.urdf"
    urdf.write_text(ELL)
    two = _segments(hri, urdf)
    assert [s["segment"] for s in two] == ["l_1", "l_2"]
    axes = sorted(np.argmax(np.abs(np.array(s["end_offset"]) - s["offset"])) for s in two)
    assert axes == [0, 2]  # one along each arm of the L
    assert len(_segments(hri, urdf, "--max-per-link", "1")) == 1
    assert len(_segments(hri, urdf, "--min-gain", "0.95")) == 1
    assert len(_segments(hri, urdf, "--min-gain", "0.5")) == 2
    code, _, err = hri("robot", "shapes", urdf, "--max-per-link", "0")
    assert code == 2 and "max-per-link" in err


def test_profile_is_refused_before_writing(tmp_path, hri, monkeypatch):
    """``-o`` on a URDF without an arm fails before any fit; a fit the configuration
    refuses (radius > 1 m) is one line, exit 2, and no file."""
    from hri_tools.robot import shape_fit

    flat = tmp_path / "flat.urdf"
    flat.write_text('<robot name="f"><link name="a"><collision><geometry>'
                    '<box size="0.1 0.1 0.1"/></geometry></collision></link></robot>')

    def boom(*args, **kwargs):
        raise AssertionError("fitted before the chain was checked")

    with monkeypatch.context() as m:
        m.setattr(shape_fit, "fit_robot", boom)
        code, _, err = hri("robot", "shapes", flat, "-o", tmp_path / "f.yaml")
    assert code == 2 and "no revolute joint" in err and err.count("\n") == 1
    big = tmp_path / "big.urdf"
    big.write_text("""<robot name="big">
      <link name="a"><collision><geometry><box size="3 3 0.1"/></geometry></collision></link>
      <link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint></robot>""")
    out = tmp_path / "big.yaml"  # one cylinder: along x, r = 1.5 m
    code, _, err = hri("robot", "shapes", big, "-o", out, "--max-per-link", "1")
    assert code == 2 and err.count("\n") == 1, err
    assert "big.urdf" in err and "radius" in err and not out.exists()
    code, _, err = hri("robot", "shapes", big, "--max-per-link", "1")
    assert code == 0, err


def test_bad_urdf_and_missing_mesh_are_one_line_exit_2(tmp_path, hri):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'></robot>")
    code, _, err = hri("robot", "shapes", bad)
    assert code == 2 and err.count("\n") == 1 and "bad.urdf" in err and "XML" in err
    missing = tmp_path / "m.urdf"
    missing.write_text("<robot name='r'><link name='a'><collision><geometry>"
                       "<mesh filename='package://robot/meshes/gone.stl'/></geometry>"
                       "</collision></link></robot>")
    code, _, err = hri("robot", "shapes", missing)
    assert code == 2 and err.count("\n") == 1 and "gone.stl" in err, err


def test_flat_geometry_strict_json_and_plot(tmp_path, hri):
    """A flat plate (0.1 × 0.2 m): one cylinder along its length, as wide as the plate
    (the least capsule volume), coverage 1, no volume ratio (null, not Infinity);
    --plot writes a PNG, the same bytes twice."""
    import json

    import trimesh

    trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0.1, 0.2, 0], [0, 0.2, 0]],
                    [[0, 1, 2], [0, 2, 3]]).export(tmp_path / "plate.stl")
    urdf = tmp_path / "r.urdf"
    urdf.write_text('<robot name="f"><link name="a"><collision><geometry>'
                    '<mesh filename="plate.stl"/></geometry></collision></link></robot>')
    png = tmp_path / "fit.png"
    code, out, err = hri("robot", "shapes", urdf, "--json", "--plot", png,
                         "--max-per-link", "1")
    assert code == 0, err

    def refuse(name: str) -> None:
        raise AssertionError(f"not strict JSON: {name}")

    data = json.loads(out, parse_constant=refuse)
    (link,) = data["links"]
    assert link["coverage"] == 1.0 and link["volume_ratio"] is None
    assert data["chain"] is None
    (seg,) = data["segments"]
    assert seg["radius"] == pytest.approx(0.05, abs=3e-6)
    axis = np.abs(np.subtract(seg["end_offset"], seg["offset"]))
    assert axis == pytest.approx([0, 0.2, 0], abs=1e-5)  # ends rounded outwards
    first = png.read_bytes()
    assert first.startswith(b"\x89PNG")
    code, _, err = hri("robot", "shapes", urdf, "--plot", png, "--force", "--max-per-link", "1")
    assert code == 0, err
    assert png.read_bytes() == first
    code, _, err = hri("robot", "shapes", urdf, "-o", tmp_path / "p.yaml")
    assert code == 2 and "no revolute joint" in err


@pytest.mark.parametrize("geometry,needle", [
    ('<box size="0.1 -0.1 0.1"/>', "box size"),
    ('<box size="0.1 0.1"/>', "expected 3"),
    ('<cylinder radius="0.1"/>', "'length'"),
    ('<sphere radius="nan"/>', "'radius'"),
    ('<mesh/>', "needs a filename"),
    ('<mesh filename="x.stl" scale="1 1"/>', "scale"),
    ('<plane normal="0 0 1"/>', "not one of box"),
])
def test_each_geometry_error_names_the_link(tmp_path, geometry, needle):
    from hri_tools.robot import RobotError

    urdf = tmp_path / "r.urdf"
    (tmp_path / "x.stl").write_text("solid x\nendsolid x\n")
    urdf.write_text(f'<robot name="r"><link name="arm"><collision><geometry>{geometry}'
                    '</geometry></collision></link></robot>')
    with pytest.raises(RobotError, match=needle) as err:
        fit_robot(urdf)
    assert "'arm'" in str(err.value) or "x.stl" in str(err.value)


def test_unreadable_mesh_and_bad_options(tmp_path):
    from hri_tools.robot import RobotError
    from hri_tools.robot.collision import MeshError

    (tmp_path / "x.stl").write_text("not a mesh")
    urdf = tmp_path / "r.urdf"
    urdf.write_text('<robot name="r"><link name="arm"><collision><geometry>'
                    '<mesh filename="x.stl"/></geometry></collision></link></robot>')
    with pytest.raises(MeshError) as err:
        fit_robot(urdf)
    assert err.value.path.endswith("x.stl")
    for kwargs in ({"padding": -0.01}, {"padding": float("nan")}, {"max_parts": 0}):
        with pytest.raises(RobotError):
            fit_robot(urdf, **kwargs)


def _margin(points: np.ndarray, c: Cylinder) -> float:
    """Least distance (m) from the points to the cylinder's surface, negative outside
    (exact: no tolerance)."""
    d = c.b - c.a
    ell = float(np.linalg.norm(d))
    u = d / ell
    t = (points - c.a) @ u
    rho = np.linalg.norm(np.cross(points - c.a, u), axis=1)
    return float(np.min(np.minimum(c.radius - rho, np.minimum(t, ell - t))))


def _primitive(kind: str, size: tuple, rpy, xyz=(0.0, 0.0, 0.0)):
    from hri_tools.geometry.transforms import homogeneous, rpy_to_matrix
    from hri_tools.robot.collision import Geometry

    return Geometry("l", kind, homogeneous(rpy_to_matrix(rpy), xyz), tuple(size), None,
                    (1.0, 1.0, 1.0), "collision")


@pytest.mark.parametrize("padding", [0.0, 0.01])
def test_tilted_disc_is_held_after_rounding(padding):
    """A wide, 2 mm thin cylinder turned by rpy (0.3, 0.5, 0): rounding the ends tilts
    the axis, the fit re-measures against it and holds every vertex of the primitive's
    circumscribed polyhedron, ``padding`` inside (the reviewer's case: 55 % before)."""
    from hri_tools.robot.collision import geometry_mesh
    from hri_tools.robot.shape_fit import fit_link

    g = _primitive("cylinder", (0.2, 0.002), (0.3, 0.5, 0.0), (0.01, -0.02, 0.03))
    lf = fit_link("l", [g], padding=padding)
    assert lf.coverage == 1.0
    vertices = np.asarray(geometry_mesh(g).vertices)
    margins = [_margin(vertices, c) for c in lf.cylinders]
    assert max(margins) >= padding - 1e-12, margins
    (c,) = lf.cylinders
    assert c.radius <= 0.2 / np.cos(np.pi / 64) + padding + 1e-3  # still tight


def test_containment_over_random_rotations():
    """Property: short cylinders, discs, thin boxes and spheres at seeded random
    rotations and offsets: every vertex lies inside some fitted cylinder."""
    from hri_tools.robot.collision import geometry_mesh
    from hri_tools.robot.shape_fit import fit_link

    rng = np.random.default_rng(11)
    for k in range(24):
        kind = ("cylinder", "box", "sphere")[k % 3]
        size = {"cylinder": (rng.uniform(0.01, 0.3), rng.uniform(0.001, 0.05)),
                "box": tuple(rng.uniform([0.05, 0.05, 0.001], [0.5, 0.5, 0.01])),
                "sphere": (rng.uniform(0.005, 0.2),)}[kind]
        g = _primitive(kind, size, rng.uniform(-np.pi, np.pi, 3), rng.uniform(-0.5, 0.5, 3))
        lf = fit_link("l", [g], padding=float(rng.choice([0.0, 0.005])), max_parts=1)
        vertices = np.asarray(geometry_mesh(g).vertices)
        (c,) = lf.cylinders
        assert _margin(vertices, c) >= 0.0, (kind, size)
        assert lf.coverage == 1.0


def test_package_paths_through_ros_package_path(tmp_path, monkeypatch):
    """``package://PKG/path`` outside the URDF's folders: not found (the message names
    the place), then found through ROS_PACKAGE_PATH, as an entry holding PKG and as
    an entry that is PKG."""
    import trimesh

    from hri_tools.robot.collision import MeshError, link_geometry

    meshes = tmp_path / "ws" / "mypkg" / "meshes"
    meshes.mkdir(parents=True)
    trimesh.creation.box(extents=(0.1, 0.2, 0.3)).export(meshes / "b.stl")
    urdf = tmp_path / "elsewhere" / "r.urdf"
    urdf.parent.mkdir()
    urdf.write_text('<robot name="r"><link name="a"><collision><geometry>'
                    '<mesh filename="package://mypkg/meshes/b.stl"/></geometry>'
                    '</collision></link></robot>')
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    with pytest.raises(MeshError, match=r"b\.stl") as err:
        link_geometry(urdf)
    assert err.value.path == "package://mypkg/meshes/b.stl"
    for entry in (tmp_path / "ws", tmp_path / "ws" / "mypkg"):
        monkeypatch.setenv("ROS_PACKAGE_PATH", f"{tmp_path / 'nothing'}:{entry}")
        (g,) = link_geometry(urdf)["a"]
        assert g.mesh == meshes / "b.stl"
