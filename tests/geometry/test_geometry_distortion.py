"""ROS/OpenCV distortion: forward model, Jacobian, inverse, ray table, camera."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import root

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.distortion import (
    DistortedCamera,
    DistortionError,
    camera_with_distortion,
    coefficients,
    distort,
    fold_radius,
    jacobian,
    lens_summary,
    undistort,
)

PLUMB_BOB = (0.12, -0.25, 0.001, -0.0008, 0.09)
RATIONAL = (0.35, -0.12, 0.0012, -0.0007, 0.02, 0.25, -0.03, 0.004)


def opencv_formula(x: float, y: float, d: tuple[float, ...]) -> tuple[float, float]:
    """The model as OpenCV's documentation writes it (cv::projectPoints), one point,
    D = (k1, k2, p1, p2[, k3[, k4, k5, k6]])."""
    k1, k2, p1, p2, k3, k4, k5, k6 = (list(d) + [0.0] * 8)[:8]
    r2 = x * x + y * y
    radial = (1 + k1 * r2 + k2 * r2**2 + k3 * r2**3) / (1 + k4 * r2 + k5 * r2**2 + k6 * r2**3)
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return xd, yd


@pytest.mark.parametrize("model, d", [("plumb_bob", PLUMB_BOB),
                                      ("rational_polynomial", RATIONAL)])
def test_forward_model_is_opencv_s(model: str, d: tuple[float, ...]) -> None:
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-0.9, 0.9, (2, 200))
    xd, yd = distort(x, y, coefficients(model, d))
    want = np.array([opencv_formula(a, b, d) for a, b in zip(x, y, strict=True)])
    np.testing.assert_allclose(np.stack([xd, yd], -1), want, rtol=0, atol=1e-14)


@pytest.mark.parametrize("d", [PLUMB_BOB, RATIONAL])
def test_jacobian_matches_finite_differences(d: tuple[float, ...]) -> None:
    k = coefficients("rational_polynomial", d)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-0.8, 0.8, (2, 50))
    J = jacobian(x, y, k)
    h = 1e-6
    for col, (dx, dy) in enumerate(((h, 0.0), (0.0, h))):
        p = np.stack(distort(x + dx, y + dy, k), -1)
        m = np.stack(distort(x - dx, y - dy, k), -1)
        np.testing.assert_allclose(J[..., col], (p - m) / (2 * h), atol=1e-8)


@pytest.mark.parametrize("model, d", [("plumb_bob", PLUMB_BOB),
                                      ("rational_polynomial", RATIONAL)])
def test_undistort_inverts_and_matches_scipy_root(model: str, d: tuple[float, ...]) -> None:
    k = coefficients(model, d)
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-0.9, 0.9, (2, 300))
    xd, yd = distort(x, y, k)
    ux, uy, ok = undistort(xd, yd, k)
    assert ok.all()
    np.testing.assert_allclose(ux, x, atol=1e-10)
    np.testing.assert_allclose(uy, y, atol=1e-10)
    for i in range(0, 300, 30):  # an independent solver on a sample
        sol = root(lambda p, i=i: np.array(distort(p[0], p[1], k)) - [xd[i], yd[i]],
                   [xd[i], yd[i]], tol=1e-14)
        np.testing.assert_allclose(sol.x, [ux[i], uy[i]], atol=1e-9)


def test_undistort_refuses_beyond_the_fold() -> None:
    # r_d = r − 0.5 r³ peaks at r = √(2/3), r_d = 0.544: no preimage beyond it
    k = coefficients("plumb_bob", (-0.5, 0, 0, 0, 0))
    x, y, ok = undistort(np.array([0.3, 0.53, 0.56, 0.9]), np.zeros(4), k)
    assert ok.tolist() == [True, True, False, False]
    assert np.isnan(x[2:]).all() and np.isnan(y[2:]).all()
    assert abs(x[1] - 0.53 / (1 - 0.5 * x[1] ** 2)) < 1e-9  # the near branch
    assert abs(x[1]) < np.sqrt(2 / 3)


@pytest.mark.parametrize("model, d", [("plumb_bob", PLUMB_BOB),
                                      ("rational_polynomial", RATIONAL)])
def test_ray_table_projects_to_pixel_centres(model: str, d: tuple[float, ...]) -> None:
    cam = DistortedCamera(160, 120, 140.0, 141.0, 79.3, 60.2, model, d)
    rays = cam.rays
    assert rays.shape == (120, 160, 2) and not rays.flags.writeable
    assert cam.n_invalid_rays == 0
    v, u = np.mgrid[0:120, 0:160]
    z = np.linspace(0.5, 3.0, 120 * 160).reshape(120, 160)
    p = np.stack([rays[..., 0] * z, rays[..., 1] * z, z], -1)
    uv = cam.project(p.reshape(-1, 3)).reshape(120, 160, 2)
    np.testing.assert_allclose(uv[..., 0], u, atol=1e-8)
    np.testing.assert_allclose(uv[..., 1], v, atol=1e-8)
    np.testing.assert_allclose(cam.back_project(u, v, z), p, atol=1e-12)
    # and not a pinhole: the rays differ by more than a pixel somewhere
    pin = cam.pinhole().rays
    assert np.abs(rays - pin).max() * cam.fx > 1


def test_ray_bounds_are_monotone_and_hold_every_ray() -> None:
    cam = DistortedCamera(80, 60, 70.0, 70.0, 39.5, 29.5, "plumb_bob", PLUMB_BOB)
    xa, xb, ya, yb = cam.ray_bounds
    for a in (xa, xb, ya, yb):
        assert np.all(np.diff(a) >= 0)
    x, y = cam.rays[..., 0], cam.rays[..., 1]
    assert np.all(xa >= x.max(axis=0)) and np.all(xb <= x.min(axis=0))
    assert np.all(ya >= y.max(axis=1)) and np.all(yb <= y.min(axis=1))


def test_scaled_keeps_the_distortion() -> None:
    cam = DistortedCamera(640, 480, 600.0, 600.0, 319.5, 239.5, "plumb_bob", PLUMB_BOB)
    half = cam.scaled(320, 240)
    assert isinstance(half, DistortedCamera) and half.d == cam.d
    assert (half.fx, half.cx) == (300.0, 159.75)


def test_zero_distortion_is_the_pinhole_itself() -> None:
    pin = PinholeCamera(64, 48, 50.0, 50.0, 31.5, 23.5)
    assert camera_with_distortion(pin, "plumb_bob", np.zeros(5)) is pin
    assert camera_with_distortion(pin, "", []) is pin
    assert camera_with_distortion(pin, "equidistant", np.zeros(4)) is pin
    cam = camera_with_distortion(pin, "plumb_bob", PLUMB_BOB)
    assert isinstance(cam, DistortedCamera) and cam.distorted and not pin.distorted
    np.testing.assert_allclose(pin.rays[..., 0][0], (np.arange(64) - 31.5) / 50.0)


@pytest.mark.parametrize("model, d, says", [
    ("equidistant", (0.1, 0.0, 0.0, 0.0), "not supported"),
    ("", (0.1, 0.0, 0.0, 0.0, 0.0), "not supported"),
    ("plumb_bob", (0.1, 0.0, 0.0, 0.0, 0.0, 0.2), "takes 5 coefficients"),
    ("plumb_bob", (0.1, np.nan, 0.0, 0.0, 0.0), "not finite"),
])
def test_bad_distortions_are_refused(model: str, d: tuple[float, ...], says: str) -> None:
    pin = PinholeCamera(64, 48, 50.0, 50.0, 31.5, 23.5)
    with pytest.raises(DistortionError, match=says) as exc:
        camera_with_distortion(pin, model, d)
    assert exc.value.model == model


def test_short_plumb_bob_is_padded() -> None:
    np.testing.assert_array_equal(coefficients("plumb_bob", (0.1, 0.2, 0.0, 0.0)),
                                  [0.1, 0.2, 0, 0, 0, 0, 0, 0])


#: a rational model whose radial part r g(r) rises to 0.5728 at r = 0.9492, falls to
#: 0.5127 at r ≈ 1.37 and rises again without bound: past the fold, every distorted
#: radius has a second-branch preimage with a positive Jacobian determinant
FOLDING = (-0.5, 0.1, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0)


def _radial_brute(d: tuple[float, ...]) -> tuple[float, float]:
    """The fold radius and the largest distorted radius before it, by dense sampling of
    r g(r) along x (no tangential terms): the first sample where it stops rising."""
    r = np.linspace(0.0, 3.0, 3_000_001)
    h = np.array(opencv_formula(r, 0.0 * r, d)[0])  # type: ignore[arg-type]
    i = int(np.argmax(np.diff(h) <= 0))
    assert i > 0
    return float(r[i]), float(h[: i + 1].max())


@pytest.mark.parametrize("d", [FOLDING, (-0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
                               (-0.5, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)])
def test_fold_radius_is_where_the_radial_part_stops_rising(d: tuple[float, ...]) -> None:
    r_brute, _ = _radial_brute(d)
    assert abs(fold_radius(coefficients("rational_polynomial", d)) - r_brute) < 2e-6


def test_no_fold_is_infinite() -> None:
    assert fold_radius(coefficients("plumb_bob", PLUMB_BOB)) == np.inf
    assert fold_radius(coefficients("rational_polynomial", RATIONAL)) == np.inf
    assert fold_radius(coefficients("plumb_bob", ())) == np.inf
    # a pole of g before any fold: the denominator 1 − s reaches 0 at r = 1
    assert fold_radius(coefficients("rational_polynomial", (0, 0, 0, 0, 0, -1, 0, 0))) == 1.0


def test_a_model_that_rises_again_gives_no_second_branch() -> None:
    k = coefficients("rational_polynomial", FOLDING)
    r_fold, h_max = _radial_brute(FOLDING)
    rd = np.array([0.3, 0.52, 0.57, 0.58, 0.7, 1.5, 4.0])  # 0.52, 0.57: three preimages
    x, y, ok = undistort(rd, np.zeros_like(rd), k)
    assert ok.tolist() == [True, True, True, False, False, False, False]
    assert np.isnan(x[~ok]).all() and np.isnan(y[~ok]).all()
    assert (np.abs(x[ok]) < r_fold).all()
    np.testing.assert_allclose(distort(x[ok], y[ok], k)[0], rd[ok], atol=1e-10)
    # the refused radii do have a solution, on the branch past the fold, where the
    # Jacobian determinant is positive (the old check alone accepted it)
    for r in rd[~ok]:
        sol = root(lambda p, r=r: np.array(distort(p[0], p[1], k)) - [r, 0.0], [3.0, 0.0],
                   tol=1e-14)
        assert np.abs(np.array(distort(sol.x[0], sol.x[1], k)) - [r, 0.0]).max() < 1e-12
        assert sol.x[0] > 1.3
        assert np.linalg.det(jacobian(sol.x[0], sol.x[1], k)) > 0
    assert h_max < 0.58


def test_camera_beyond_the_fold_has_nan_rays_never_a_second_branch() -> None:
    cam = DistortedCamera(160, 120, 100.0, 100.0, 79.5, 59.5, "rational_polynomial", FOLDING)
    r_fold, h_max = _radial_brute(FOLDING)
    v, u = np.mgrid[0:120, 0:160]
    rd = np.hypot((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy)
    bad = np.isnan(cam.rays[..., 0])
    assert np.array_equal(bad, np.isnan(cam.rays[..., 1]))
    # brute force: no ray exactly where the distorted radius is past the fold's peak
    assert np.abs(rd - h_max).min() > 1e-5  # no pixel on the edge (h_max is to ~1e-12)
    assert np.array_equal(bad, rd > h_max)
    assert cam.n_invalid_rays == int((rd > h_max).sum()) > 1000
    r = np.hypot(cam.rays[..., 0], cam.rays[..., 1])[~bad]
    assert r.max() < r_fold <= cam.fold_radius + 2e-6
    assert np.isnan(cam.back_project(u[bad], v[bad], np.ones(bad.sum()))[:, :2]).all()
    s = lens_summary(cam)
    assert s["distortion"] == "rational_polynomial" and s["invalid_rays"] == cam.n_invalid_rays
    assert s["fold_radius"] == cam.fold_radius and s["d"] == list(FOLDING)


def test_plumb_bob_without_a_fold_is_unchanged() -> None:
    """No fold: every pixel has its ray, and the table is the independent solver's."""
    cam = DistortedCamera(96, 72, 60.0, 61.0, 47.3, 35.2, "plumb_bob", PLUMB_BOB)
    assert cam.fold_radius == np.inf and cam.n_invalid_rays == 0
    for v, u in [(0, 0), (0, 95), (71, 0), (71, 95), (35, 47), (10, 80)]:
        xd, yd = (u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy
        sol = root(lambda p, xd=xd, yd=yd: np.array(distort(p[0], p[1], cam.k)) - [xd, yd],
                   [xd, yd], tol=1e-14)
        np.testing.assert_allclose(cam.rays[v, u], sol.x, atol=1e-10)
    s = lens_summary(cam)
    assert s["fold_radius"] is None and s["invalid_rays"] == 0


def test_a_pinhole_lens_summary_is_plain() -> None:
    s = lens_summary(PinholeCamera(64, 48, 50.0, 50.0, 31.5, 23.5))
    assert s == {"width": 64, "height": 48, "distortion": "none", "d": [],
                 "fold_radius": None, "invalid_rays": 0}
