"""A RealSense-style log (driver topics, the TF chain through camera_link, 16UC1 with a
0.25 mm scale, plumb_bob with D ≠ 0) gives the cloud of its plain twin (pinhole,
32FC1 metres, one static transform) and the ray-cast truth, to 1 mm; read without
undoing the distortion (or the scale) it does not.

The clouds are read as every command reads them: through :mod:`hri_tools.frames`
(``FrameSource`` with the twin's topics and depth scale: its camera, its extrinsics
and each frame's depth and T_bd), then ``depth_to_cloud``. The references are
independent of that path: the ray-cast truth of each pixel and the TF chain composed
here (:func:`compose`)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from hri_tools.frames import FrameSource, Topics
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.distortion import DistortedCamera
from hri_tools.geometry.transforms import invert, transform_points
from hri_tools.logs import LogReader
from hri_tools.logs.frames import iter_depth_frames
from hri_tools.robot import load_robot
from hri_tools.sensing.cloud import VALID, Cloud, depth_to_cloud
from tests.sensing.realsense_log import (
    FOLDING_D,
    L515_SCALE,
    PLUMB_BOB,
    H,
    K,
    RayScene,
    Twins,
    W,
    make_twins,
)

TOL = 1e-3  # m
BASE = "base_link"


@pytest.fixture(scope="module")
def twins(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Twins]:
    scene = RayScene()
    try:
        yield make_twins(tmp_path_factory.mktemp("realsense"), scene)
    finally:
        scene.close()


def compose(static: dict[tuple[str, str], np.ndarray], root: str, frame: str) -> np.ndarray:
    """The pose of ``frame`` in ``root`` along the static TF tree (child → parent walk)."""
    parent = {c: (p, T) for (p, c), T in static.items()}
    T = np.eye(4)
    f = frame
    while f != root:
        p, T_pc = parent[f]  # KeyError: the chain is broken (the test fails)
        T = T_pc @ T
        f = p
    return T


def read_clouds(path: Path, depth_topic: str, *, depth_scale: float | None = None,
                ignore_distortion: bool = False) -> tuple[list[Cloud], PinholeCamera]:
    """Our reading path, every frame of the log: :class:`FrameSource` over the twin's
    topics and depth scale gives the camera (its CameraInfo, a ray table for D ≠ 0)
    and, per frame, the depth and T_bd; then ``depth_to_cloud``. On the way, the
    source's extrinsics are checked against the chain :func:`compose` builds from
    /tf_static, and each frame's T_bd against the source's."""
    with LogReader(path) as r:
        src = FrameSource(r, load_robot(), Topics(depth=depth_topic, depth_scale=depth_scale))
        T_ref = compose(r.tf_static(), BASE, src.camera_model.frame_id)
        assert src.extrinsics.source == "tf_static" and src.extrinsics.T_bd is not None
        np.testing.assert_allclose(src.extrinsics.T_bd, T_ref, atol=1e-12)
        cam = src.camera
        if ignore_distortion:
            cam = cam.pinhole()  # type: ignore[attr-defined]
        clouds = []
        for fr in src.frames():
            assert not fr.skipped and fr.T_bd is not None, fr.skipped
            np.testing.assert_array_equal(fr.T_bd, src.extrinsics.T_bd)
            clouds.append(depth_to_cloud(fr.depth, cam, fr.T_bd))
        assert len(clouds) == 2
        return clouds, cam


def source_T_bd(path: Path, depth_topic: str) -> np.ndarray:
    """The extrinsics :class:`FrameSource` finds for ``depth_topic`` (from the log's TF)."""
    with LogReader(path) as r:
        T = FrameSource(r, load_robot(), Topics(depth=depth_topic)).extrinsics.T_bd
        assert T is not None
        return T


def _errors(cloud: Cloud, truth_points: np.ndarray, truth_z: np.ndarray) -> np.ndarray:
    """Per pixel with a truth reading in the working range, ‖ours − truth‖ (m); every
    such pixel must be valid in ours."""
    inside = (truth_z >= 0.41) & (truth_z <= 3.99)
    assert inside.sum() > 0.8 * inside.size
    assert (cloud.status[inside] == VALID).all()
    assert (cloud.status[truth_z == 0] != VALID).all()
    return np.linalg.norm(cloud.points[inside] - truth_points[inside], axis=-1)


def test_logs_are_what_the_drivers_publish(twins: Twins) -> None:
    with LogReader(twins.realsense) as r:
        assert {"/camera/depth/image_rect_raw", "/camera/depth/camera_info",
                "/tf_static"} <= set(r.topics)
        assert set(r.tf_static()) == {("base_link", "camera_link"),
                                      ("camera_link", "camera_depth_frame"),
                                      ("camera_depth_frame", "camera_depth_optical_frame")}
        cam = r.image_camera("/camera/depth/image_rect_raw").camera
        assert isinstance(cam, DistortedCamera) and cam.d == PLUMB_BOB
        f = next(iter_depth_frames(r, "/camera/depth/image_rect_raw", joints_topic=None,
                                   depth_scale=L515_SCALE))
        assert f.depth.dtype == np.float32
    with LogReader(twins.plain) as r:
        assert type(r.image_camera().camera) is PinholeCamera
        f = next(iter_depth_frames(r, joints_topic=None))
        assert f.depth.dtype == np.float32 and not f.depth.flags.writeable


def test_plain_twin_is_the_truth_to_1mm(twins: Twins) -> None:
    clouds, cam = read_clouds(twins.plain, "/camera/depth/image_raw")
    assert type(cam) is PinholeCamera
    np.testing.assert_allclose(source_T_bd(twins.plain, "/camera/depth/image_raw"),
                               twins.T_bo, atol=1e-9)
    for cloud in clouds:
        err = _errors(cloud, twins.truth_plain.points, twins.truth_plain.z)
        assert err.max() < TOL, err.max()


def test_realsense_twin_is_the_truth_to_1mm(twins: Twins) -> None:
    clouds, cam = read_clouds(twins.realsense, "/camera/depth/image_rect_raw",
                              depth_scale=L515_SCALE)
    assert isinstance(cam, DistortedCamera) and cam.d == PLUMB_BOB
    assert cam.n_invalid_rays == 0
    # the chain base_link → camera_link → camera_depth_frame → optical, composed
    np.testing.assert_allclose(source_T_bd(twins.realsense, "/camera/depth/image_rect_raw"),
                               twins.T_bo, atol=1e-9)
    for cloud in clouds:
        err = _errors(cloud, twins.truth_realsense.points, twins.truth_realsense.z)
        assert err.max() < TOL, err.max()


def test_without_undoing_the_distortion_it_fails(twins: Twins) -> None:
    """The check bites: the same pixels read as a pinhole are centimetres off."""
    (cloud, _), _ = read_clouds(twins.realsense, "/camera/depth/image_rect_raw",
                                depth_scale=L515_SCALE, ignore_distortion=True)
    err = _errors(cloud, twins.truth_realsense.points, twins.truth_realsense.z)
    assert err.max() > 10 * TOL, err.max()
    assert np.median(err) > TOL
    # read as millimetres: 4× too far, beyond the working range almost everywhere
    (wrong_scale, _), _ = read_clouds(twins.realsense, "/camera/depth/image_rect_raw")
    assert wrong_scale.valid.sum() < 0.1 * (twins.truth_realsense.z > 0).sum()


def _cross_errors(cloud_b: Cloud, twins: Twins) -> tuple[np.ndarray, int]:
    """Twin B's points projected into twin A's pinhole camera, against A's depth
    interpolated bilinearly in 1/z (exact on a plane) from 4 neighbours on the plane
    B's pixel saw (its body and link, one normal): distance along the ray (m) per
    compared point, and how many were compared. Only on the floor and the wall:
    pybullet's ray hits on the other bodies (a convex cast) lie within ~1 mm of their
    surface, exact for each pixel's truth (the depth is the hit's) but too rough to
    interpolate between pixels; on these two they are exact
    (:func:`test_floor_and_wall_hits_are_exact`). A's depth is its ray-cast truth."""
    b_points = cloud_b.valid_points()
    b_body = twins.truth_realsense.body[cloud_b.valid]
    b_link = twins.truth_realsense.link[cloud_b.valid]
    fx, fy, cx, cy = K
    a = twins.truth_plain
    depth_a = a.z
    p = transform_points(invert(twins.T_bo), b_points)
    x, y = p[:, 0] / p[:, 2], p[:, 1] / p[:, 2]
    u, v = fx * x + cx, fy * y + cy
    u0, v0 = np.floor(u).astype(int), np.floor(v).astype(int)
    ok = (u0 >= 0) & (v0 >= 0) & (u0 + 1 < depth_a.shape[1]) & (v0 + 1 < depth_a.shape[0])
    u0, v0, u, v, p, x, y = u0[ok], v0[ok], u[ok], v[ok], p[ok], x[ok], y[ok]
    b_body, b_link = b_body[ok], b_link[ok]
    corners = [(v0, u0), (v0, u0 + 1), (v0 + 1, u0), (v0 + 1, u0 + 1)]
    body = np.stack([a.body[c] for c in corners])
    link = np.stack([a.link[c] for c in corners])
    normal = np.stack([a.normal[c] for c in corners])
    z4 = np.stack([depth_a[c] for c in corners])
    same = (body == b_body).all(0) & (link == b_link).all(0) & (z4 > 0).all(0)
    same &= np.abs(normal - normal[0]).max(axis=(0, 2)) < 1e-9
    same &= np.isin(b_body, (twins.floor, twins.wall))
    du, dv = u - u0, v - v0
    w = np.stack([(1 - du) * (1 - dv), du * (1 - dv), (1 - du) * dv, du * dv])
    with np.errstate(divide="ignore"):
        z_a = 1.0 / (w / np.where(z4 > 0, z4, np.inf)).sum(0)
    ray = np.sqrt(1 + x * x + y * y)
    err = np.abs(z_a - p[:, 2]) * ray
    return err[same], int(same.sum())


def test_floor_and_wall_hits_are_exact(twins: Twins) -> None:
    for t in (twins.truth_plain, twins.truth_realsense):
        floor, wall = t.points[t.body == twins.floor], t.points[t.body == twins.wall]
        assert len(floor) > 5000 and len(wall) > 20000
        assert np.abs(floor[:, 2]).max() < 1e-9 and np.abs(wall[:, 0] + 1.19).max() < 1e-9


def test_the_twins_give_the_same_cloud_to_1mm(twins: Twins) -> None:
    clouds_b, _ = read_clouds(twins.realsense, "/camera/depth/image_rect_raw",
                              depth_scale=L515_SCALE)
    for cloud_b in clouds_b:
        err, n = _cross_errors(cloud_b, twins)
        assert n > 0.5 * cloud_b.valid.sum()
        assert err.max() < TOL, err.max()
    # and the same comparison bites on the pinhole reading of twin B
    (wrong, _), _ = read_clouds(twins.realsense, "/camera/depth/image_rect_raw",
                                depth_scale=L515_SCALE, ignore_distortion=True)
    err_w, _ = _cross_errors(wrong, twins)
    assert err_w.max() > 10 * TOL


def _run_json(capsys, monkeypatch, *args: str) -> tuple[dict, str]:
    """``hri ARGS`` in this process: its JSON summary and its stderr."""
    from cli.common import run as run_cli
    from cli.main import hri

    capsys.readouterr()
    monkeypatch.setattr("sys.argv", ["hri", *args])
    code = run_cli(hri)
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out), err


def _kept(path: Path) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per frame of a ``hri filter -o`` log: the label image and the kept points."""
    from hri_tools.filtering.export import LABELS_TOPIC, OBSTACLES_TOPIC

    with LogReader(path) as r:
        labels = [np.asarray(im.array) for im in r.images(LABELS_TOPIC)]
        kept = [c.points for c in r.pointclouds(OBSTACLES_TOPIC)]
    assert len(labels) == len(kept) == 2
    return labels, kept


def _kept_nearby(points: np.ndarray, camera: PinholeCamera, labels: np.ndarray,
                 T_bo: np.ndarray) -> np.ndarray:
    """Per base-frame point: is one of the 2×2 pixels around its projection into
    ``camera`` (at pose ``T_bo``) labelled kept in ``labels``?"""
    from hri_tools.filtering.labels import KEPT

    uv = camera.project(transform_points(invert(T_bo), points))
    u0, v0 = np.floor(uv[:, 0]).astype(int), np.floor(uv[:, 1]).astype(int)
    out = np.zeros(len(points), dtype=bool)
    for dv in (0, 1):
        for du in (0, 1):
            u, v = u0 + du, v0 + dv
            ok = (u >= 0) & (v >= 0) & (u < labels.shape[1]) & (v < labels.shape[0])
            out[ok] |= labels[v[ok], u[ok]] == KEPT
    return out


def test_hri_filter_gives_both_twins_the_same_kept_cloud(twins: Twins, tmp_path: Path,
                                                         capsys, monkeypatch) -> None:
    """End to end through ``hri filter --json -o``: the RealSense twin with
    ``--depth-topic`` and ``--depth-scale``.

    The 1 mm claim is checked per pixel: each twin's kept points (written in pixel
    order) are its ray-cast truth at the pixels labelled kept, to 1 mm. Between the
    twins no pixel sees the same surface point (the lenses sample the scene
    differently), so what is compared there is bounded by the sampling, not by the
    reading:

    - the decisions: a kept point of one twin, projected into the other's image, has a
      kept pixel among the 2×2 around it (measured: 100 % and 99.98 %; bound 99.9 %);
    - the pixel counts differ by the lenses' sampling density, a few per cent (bound 6 %);
    - nearest-neighbour distances between the kept clouds: two samplings of one
      surface at spacing s = z / f (≈ 10 mm at 3 m, 300 px) have a median
      nearest-neighbour distance of ≈ 0.4 s (measured 3.9 mm; bound 5 mm) and a tail
      of up to ≈ 0.7 s face-on, more on the floor seen at a grazing angle and at the
      edges of what is kept (a pixel inside the shapes or the reach crop in one twin,
      just outside in the other; occlusion boundaries): p99 measured 11.5 mm, bound
      15 mm; the centroids differ by 2.4 mm (bound 4 mm). The previous bounds (5 mm
      median, 20 mm p99) were loose only in the tail; a tighter median would test the
      sampling, not the reading."""
    from scipy.spatial import cKDTree

    from hri_tools.filtering.labels import KEPT

    a, err_a = _run_json(capsys, monkeypatch, "filter", str(twins.plain), "-o",
                         str(tmp_path / "a.mcap"), "--json")
    b, err_b = _run_json(capsys, monkeypatch, "filter", str(twins.realsense), "--depth-topic",
                         "/camera/depth/image_rect_raw", "--depth-scale", str(L515_SCALE),
                         "-o", str(tmp_path / "b.mcap"), "--json")
    assert a["filtered"] == b["filtered"] == 2
    assert "camera_link" in b["extrinsics"]["detail"]
    assert a["camera"]["distortion"] == "none" and a["camera"]["invalid_rays"] == 0
    assert b["camera"]["distortion"] == "plumb_bob" and b["camera"]["d"] == list(PLUMB_BOB)
    assert b["camera"]["invalid_rays"] == 0 and "warning" not in err_a + err_b
    for key in ("robot", "kept"):
        assert a["pixels"][key] > 1000
        assert abs(b["pixels"][key] / a["pixels"][key] - 1) < 0.06, (key, a, b)
    labels_a, kept_a = _kept(tmp_path / "a.mcap")
    labels_b, kept_b = _kept(tmp_path / "b.mcap")
    for labels, kept, truth in ((labels_a, kept_a, twins.truth_plain),
                                (labels_b, kept_b, twins.truth_realsense)):
        for lab_f, pts in zip(labels, kept, strict=True):
            want = truth.points[lab_f == KEPT]
            assert len(pts) == len(want) > 1000
            assert np.linalg.norm(pts - want, axis=1).max() < TOL
    pin_a = PinholeCamera(W, H, *K)
    lens_b = DistortedCamera(W, H, *K, "plumb_bob", PLUMB_BOB)
    for pa, pb_, la, lb in zip(kept_a, kept_b, labels_a, labels_b, strict=True):
        # the same decisions: a point kept in one twin is kept in the other where it sees it
        assert _kept_nearby(pb_, pin_a, la, twins.T_bo).mean() > 0.999
        assert _kept_nearby(pa, lens_b, lb, twins.T_bo).mean() > 0.999
        # the same surfaces, to the sampling
        assert np.linalg.norm(pa.mean(0) - pb_.mean(0)) < 0.004
        d_ba, _ = cKDTree(pa).query(pb_)
        d_ab, _ = cKDTree(pb_).query(pa)
        assert np.median(d_ba) < 0.005 and np.median(d_ab) < 0.005
        assert np.percentile(d_ba, 99) < 0.015 and np.percentile(d_ab, 99) < 0.015
    # read as millimetres (no --depth-scale), every reading is 4× too far
    wrong, _ = _run_json(capsys, monkeypatch, "filter", str(twins.realsense), "--depth-topic",
                         "/camera/depth/image_rect_raw", "--json")
    assert wrong["pixels"]["kept"] == 0 and wrong["pixels"]["robot"] == 0


@pytest.mark.parametrize("compare", [False, True])
def test_pixels_without_a_ray_are_reported(twins: Twins, capsys, monkeypatch,
                                           compare: bool) -> None:
    """A lens that folds inside the image (:data:`FOLDING_D`): ``hri filter --json``
    gives the count of pixels with no ray in ``camera.invalid_rays`` (brute force: the
    pixels whose distorted radius is past the peak of r (1 − 0.5 r²)), and one line
    on stderr says so; those pixels are no reading."""
    v, u = np.mgrid[0:H, 0:W]
    fx, fy, cx, cy = K
    rd = np.hypot((u - cx) / fx, (v - cy) / fy)
    peak = np.sqrt(2 / 3) * (1 - 0.5 * 2 / 3)
    # the nearest pixel is 1.3e-6 from the peak: its solution would lie ~1e-3 inside the
    # fold, where the slope is still ~3e-3 (Newton well conditioned): no edge case
    assert np.abs(rd - peak).min() > 1e-6
    n_bad = int((rd > peak).sum())
    assert n_bad > 1000
    args = ["filter", str(twins.folded), "--depth-topic", "/camera/depth/image_rect_raw",
            "--depth-scale", str(L515_SCALE), "--json"]
    out, err = _run_json(capsys, monkeypatch, *args, *(["--compare"] if compare else []))
    cam = out["camera"]
    assert cam["distortion"] == "plumb_bob" and cam["d"] == list(FOLDING_D)
    assert cam["invalid_rays"] == n_bad
    assert abs(cam["fold_radius"] - np.sqrt(2 / 3)) < 1e-12
    lines = [ln for ln in err.splitlines() if "warning" in ln]
    assert len(lines) == 1 and f"{n_bad} of {W * H} pixels" in lines[0]
    assert str(twins.folded) in lines[0] and "/camera/depth/image_rect_raw" in lines[0]
    if not compare:  # 2 frames: every pixel without a ray is no reading in both
        assert out["pixels"]["no_reading"] >= 2 * n_bad


def test_frames_with_joint_states_take_the_scale(twins: Twins) -> None:
    with LogReader(twins.realsense) as r:
        frames = list(r.frames("/camera/depth/image_rect_raw", depth_scale=L515_SCALE))
        raw = list(r.frames("/camera/depth/image_rect_raw"))
    assert len(frames) == 2 and all(f.matched for f in frames)
    assert raw[0].depth.dtype == np.uint16 and frames[0].depth.dtype == np.float32
    np.testing.assert_allclose(frames[0].depth, raw[0].depth * L515_SCALE, rtol=1e-6)
    np.testing.assert_allclose(frames[0].depth, twins.truth_realsense.z, atol=L515_SCALE / 2)


def test_a_scale_on_32fc1_is_refused_in_one_line(twins: Twins, capsys, monkeypatch) -> None:
    from cli.common import run as run_cli
    from cli.main import hri

    monkeypatch.setattr("sys.argv", ["hri", "filter", str(twins.plain), "--depth-scale",
                                      "0.001", "--json"])
    code = run_cli(hri)
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err
    assert "/camera/depth/image_raw" in err and "32FC1" in err


def test_replay_warns_of_pixels_without_a_ray(twins: Twins, capsys, monkeypatch,
                                              tmp_path: Path) -> None:
    """``hri replay`` on the folding lens says, once per log, how many pixels have no
    ray (the same library note as ``hri filter``), and carries it in ``--json``."""
    out, err = _run_json(capsys, monkeypatch, "replay", str(twins.folded), "--depth-topic",
                         "/camera/depth/image_rect_raw", "--depth-scale", str(L515_SCALE),
                         "--no-avoidance", "--no-figures", "-o", str(tmp_path / "r"),
                         "--json")
    (res,) = out["results"]
    notes = [n for n in res["notes"] if "have no ray" in n]
    assert len(notes) == 1 and "/camera/depth/image_rect_raw" in notes[0]
    lines = [ln for ln in err.splitlines() if "warning" in ln]
    assert len(lines) == 1 and str(twins.folded) in lines[0] and notes[0] in lines[0]
