"""Fitted shapes in the filters: pybullet_data robots rendered by pybullet next to an
obstacle, the segmentation mask as the truth, each method called directly
(``RobotFilter``) with the segments ``hri robot shapes`` fits; and how the methods
build their shapes around a fitted segment (spheres inside it, cylinders uncapped)."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools import config as cfg
from hri_tools.filtering.pipeline import RobotFilter
from hri_tools.filtering.segments import LinkSegments
from hri_tools.filtering.shapes import METHODS, build_shapes
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import invert
from hri_tools.robot import load_robot
from hri_tools.robot.profile import profile_dict
from hri_tools.sim.placement import place_sphere, random_configuration

RADIUS = 0.08  # obstacle sphere (m)
GAP = (0.03, 0.05)  # distance from the obstacle's surface to the robot's true geometry (m)
W, H = 320, 240
CONFIGURATIONS = (3, 4)  # seeds of the random configurations, two views each
CAMERA = PinholeCamera(W, H, 280.0, 280.0, 159.5, 119.5)


@pytest.fixture(scope="module")
def measured(fitted, bullet_robot):
    """(name, seed) → (gap (m), {method: [robot px removed, robot px, obstacle px
    removed, obstacle px]}, {method: fast mask == reference mask}), rendered once."""
    cache: dict[tuple[str, int], tuple] = {}

    def get(name: str, seed: int) -> tuple:
        if (name, seed) not in cache:
            cache[name, seed] = _measure(name, seed, fitted, bullet_robot)
        return cache[name, seed]

    return get


def _measure(name: str, seed: int, fitted, bullet_robot) -> tuple:
    """Each method (λ = 5, ``cylinder_caps`` on as by default: fitted segments ignore it)
    on two pybullet renderings of the robot at a random configuration (``seed``), with
    the obstacle 3-5 cm from the robot's true (pybullet collision) geometry near the
    tool, by pybullet's closest points; and whether the fast path's mask equals the
    brute-force reference's."""
    from hri_tools.sim.kinect import buffer_to_depth, look_at_pose, projection_matrix, view_matrix

    path, desc, fit = fitted(name)
    c = cfg.from_dict({"robot": profile_dict(fit, desc)})
    model = load_robot(c.robot)
    q = random_configuration(model, seed=seed, bound=2.0)
    sim = bullet_robot(path, model, q)
    b, body = sim.bullet, sim.body
    tip_name = model.chain(model.chain_names[0]).tip
    T_wr = sim.frame(tip_name) @ invert(model.link_poses(q)[tip_name])
    filters = {m: RobotFilter(model, m, 5, table=c.robot.segments, reach_margin=None,
                              min_range=0.1, max_range=10.0, cylinder_caps=True)
               for m in METHODS}
    tip = model.link_poses(q)[c.robot.target_link]
    ob, _, gap = place_sphere(sim, start_w=(T_wr @ tip)[:3, 3], radius=RADIUS, gap=GAP)
    totals = {m: np.zeros(4) for m in METHODS}
    same = dict.fromkeys(METHODS, True)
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
            ref = f(z.astype(np.float32), CAMERA, invert(T_wr) @ T_wc, q,
                    reference=True).robot_mask
            same[m] &= bool(np.array_equal(removed, ref))
            totals[m] += [(removed & robot_px).sum(), robot_px.sum(),
                          (removed & ob_px).sum(), ob_px.sum()]
    b.call("removeBody", ob)
    return gap, totals, same


def _shares(totals: dict[str, np.ndarray]) -> dict[str, tuple[float, float]]:
    return {m: (round(hit / n_robot, 4), round(wrong / n_ob, 4))
            for m, (hit, n_robot, wrong, n_ob) in totals.items()}


ROBOTS = ("panda", "iiwa", "xarm6")


@pytest.mark.parametrize("seed", CONFIGURATIONS)
@pytest.mark.parametrize("name", ROBOTS)
def test_each_method_removes_the_robot(name, seed, measured):
    """≥ 99 % of the robot's pixels removed by each method, the fast path's mask equal
    to the brute-force reference's."""
    _, totals, same = measured(name, seed)
    for m, (hit, n_robot, _, _) in totals.items():
        assert hit / n_robot >= 0.99, (name, m, _shares(totals))
    assert all(same.values()), same


@pytest.mark.parametrize("seed", CONFIGURATIONS)
@pytest.mark.parametrize("name", ROBOTS)
def test_each_method_keeps_the_obstacle(name, seed, measured):
    """≤ 0.5 % of the obstacle's pixels removed by each method, the obstacle 3-5 cm from
    the robot's true geometry (issue 15's bar)."""
    gap, totals, _ = measured(name, seed)
    assert GAP[0] <= gap <= GAP[1]
    for m, (_, _, wrong, n_ob) in totals.items():
        assert n_ob > 500, (name, n_ob)
        assert wrong / n_ob <= 0.005, f"{name} {m}: gap {gap:.3f} m, {_shares(totals)}"


def _one(ends: list[list[float]], radius: float, fitted: bool) -> LinkSegments:
    return LinkSegments(("s",), ("l",), np.ones(1, np.uint16), np.array([ends], dtype=float),
                        np.array([radius]), np.array([fitted]))


@pytest.mark.parametrize("method", METHODS)
def test_fitted_segment_shapes_hold_its_cylinder_and_stop_near_its_ends(method):
    """Around a fitted segment (0, 0, 0) → (0, 0, 0.3), r = 0.05, every method holds
    the flat cylinder (random points inside it, its rim included); no shape reaches
    past an end by more than the ball of (4.14) at d = ℓ/(λ + 1) less d/2 (spheres),
    a − d/2 of (4.20) (ellipsoids), 0 (cylinders: no caps even with caps on)."""
    lam, r, ell = 5, 0.05, 0.3
    segs = _one([[0, 0, 0], [0, 0, ell]], r, fitted=True)
    shapes = build_shapes(method, segs, lam, cylinder_caps=True)
    rng = np.random.default_rng(0)
    rho = r * np.sqrt(rng.random(20000)) * (1 - 1e-9)
    phi = rng.uniform(0, 2 * np.pi, 20000)
    z = rng.uniform(1e-9, ell - 1e-9, 20000)
    inner = np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)
    held = np.zeros(len(inner), bool)
    for s in range(shapes.n_shapes):
        held |= shapes.contains(inner, s)
    assert held.all()
    d = ell / (lam + 1) if method == "spheres" else ell / lam
    past = {"spheres": np.hypot(d / 2, r) - d / 2,
            "ellipsoids": (r + np.hypot(r, d)) / 2 - d / 2, "cylinders": 0.0}[method]
    axis = np.array([[0, 0, -past - 1e-6], [0, 0, ell + past + 1e-6]])
    for s in range(shapes.n_shapes):
        assert not shapes.contains(axis, s).any()
    beyond = _one([[0, 0, 0], [0, 0, ell]], r, fitted=False)
    if method != "ellipsoids":  # a joint-to-joint segment's shapes run farther
        far = build_shapes(method, beyond, lam, cylinder_caps=True)
        assert any(far.contains(axis, s).any() for s in range(far.n_shapes))


def test_profile_marks_its_segments_fitted(fitted):
    """``hri robot shapes``' profile sets ``fitted`` on every segment; the stand-in's
    joint-to-joint segments keep it unset."""
    _, desc, fit = fitted("panda")
    c = cfg.from_dict({"robot": profile_dict(fit, desc)})
    assert all(s.fitted for s in c.robot.segments.values())
    assert not any(s.fitted for s in cfg.Config().robot.segments.values())


@pytest.mark.parametrize("method", METHODS)
def test_padded_fitted_segment_grows_all_round_as_coverage_says(method):
    """For random points near a fitted segment, the padding that
    ``coverage.needed_padding`` says each needs is where the filter's own shapes,
    built with that padding (radius r + p; a fitted cylinder also p longer at each
    end), start to hold it: held at p + 0.2 mm, not at p − 0.2 mm."""
    from hri_tools.filtering.coverage import needed_padding

    lam, r, ell = 5, 0.04, 0.25
    base = _one([[0.01, 0.02, 0.0], [0.05, 0.0, ell]], r, fitted=True)
    x = np.random.default_rng(1).uniform([-0.08, -0.08, -0.08], [0.12, 0.1, ell + 0.08],
                                         (400, 3))
    need, _ = needed_padding(method, base, x, lam, cylinder_caps=True)
    for k in np.flatnonzero(need > 0.001)[:60]:
        for p, expect in ((need[k] + 2e-4, True), (need[k] - 2e-4, False)):
            segs = LinkSegments(base.names, base.links, base.codes, base.ends,
                                base.radii + p, base.fitted, np.array([p]))
            shapes = build_shapes(method, segs, lam, cylinder_caps=True)
            held = any(shapes.contains(x[k:k + 1], s)[0] for s in range(shapes.n_shapes))
            assert held == expect, (method, k, need[k], p)


def test_compare_on_a_recorded_log_meets_the_bar(tmp_path, hri, fitted, capsys):
    """docs/own-robot.md's ``--compare`` path, end to end on the xArm 6: the script
    records the profile and the log (the sphere 3-5 cm from the arm), then ``hri filter
    --config --compare --json``: each method removes ≥ 99 % of the arm's pixels and
    ≤ 0.5 % of the sphere's, with the brute force's labels; the script's output
    repeats byte for byte. The script runs once as a process (its command line, its
    own fit) and once in this process, at the same time, handed the session's fit of
    the same URDF (``fit_robot`` with its defaults, as the script calls it): the two
    outputs still come from two fits in two interpreters."""
    import importlib.util
    import json
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "scripts" / "own_robot_logs.py"
    outs = [tmp_path / str(k) for k in range(2)]
    spec = importlib.util.spec_from_file_location("own_robot_logs", script)
    assert spec is not None and spec.loader is not None
    own = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(own)
    path, _, fit = fitted("xarm6")
    proc = subprocess.Popen([sys.executable, str(script), str(outs[0]), "--robots", "xarm6"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def session_fit(urdf: str):
        assert urdf == path, urdf
        return fit

    own.fit_robot = session_fit
    capsys.readouterr()
    try:
        assert own.main([str(outs[1]), "--robots", "xarm6"]) == 0
        proc_out, proc_err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, proc_err
    stdouts = [proc_out, capsys.readouterr().out]
    for text in stdouts:
        assert "obstacle gap 3." in text or "obstacle gap 4." in text, text
    for name in ("xarm6.yaml", "xarm6.mcap"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes()
    code, out, err = hri("filter", outs[0] / "xarm6.mcap", "--config", outs[0] / "xarm6.yaml",
                         "--compare", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["filtered"] == data["frames"] > 20
    for m in data["methods"]:
        assert m["identical_to_brute"], m
        assert m["recall"] >= 0.99, m
        assert m["obstacle_points"] > 5000, m
        assert m["obstacle_removed"] / m["obstacle_points"] <= 0.005, m


def test_link_segments_refuse_flags_of_another_length():
    """``fitted`` and ``padding`` must give one value per segment (default: all unset,
    no padding)."""
    from hri_tools.filtering.errors import FilterError

    segs = LinkSegments(("a", "b"), ("l", "l"), np.ones(2, np.uint16), np.zeros((2, 2, 3)),
                        np.ones(2))
    assert segs.fitted.tolist() == [False, False] and segs.padding.tolist() == [0.0, 0.0]
    for kwargs in ({"fitted": np.ones(3, bool)}, {"padding": np.zeros(1)}):
        with pytest.raises(FilterError, match="for 2 segments"):
            LinkSegments(("a", "b"), ("l", "l"), np.ones(2, np.uint16), np.zeros((2, 2, 3)),
                         np.ones(2), **kwargs)
