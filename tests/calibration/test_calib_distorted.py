"""The target models of ``depth_models`` with a distorted camera: the silhouette's centre
goes through the lens (the ROS/OpenCV forward model written out here), its area
matches a brute-force count of the rays that meet the sphere, the area model inverts
it, and the depth fix finds the centre in a depth image whose pixels see through the
lens."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.calibration.depth_models import (
    centre_direction,
    sphere_image,
    target_from_area_exact,
    target_from_depth,
)
from hri_tools.geometry.distortion import DistortedCamera

RADIUS = 0.04
LENSES = [("plumb_bob", (-0.28, 0.07, 0.0015, -0.001, 0.0)),
          ("rational_polynomial", (0.3, 0.05, -0.001, 0.0012, 0.0, 0.1, 0.0, 0.0))]
CENTRES = np.array([[0.5, 0.35, 1.1], [-0.42, 0.3, 1.3], [0.05, -0.02, 0.9],
                    [-0.3, -0.28, 1.0]])


def _camera(lens: int) -> DistortedCamera:
    model, d = LENSES[lens]
    return DistortedCamera(160, 120, 120.0, 118.0, 79.3, 60.1, model, d)


def _forward(cam: DistortedCamera, p: np.ndarray) -> np.ndarray:
    """Pixels of camera-frame points by the ROS/OpenCV model, written out."""
    k1, k2, p1, p2, k3, k4, k5, k6 = (list(cam.d) + [0.0] * 8)[:8]
    x, y = p[..., 0] / p[..., 2], p[..., 1] / p[..., 2]
    r2 = x * x + y * y
    g = (1 + k1 * r2 + k2 * r2**2 + k3 * r2**3) / (1 + k4 * r2 + k5 * r2**2 + k6 * r2**3)
    xd = x * g + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * g + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return np.stack([cam.fx * xd + cam.cx, cam.fy * yd + cam.cy], -1)


@pytest.mark.parametrize("lens", range(len(LENSES)))
def test_silhouette_centre_is_projected_through_the_lens(lens: int) -> None:
    cam = _camera(lens)
    uv, _ = sphere_image(cam, CENTRES, 1e-5)  # a point-like sphere: its centre's pixel
    np.testing.assert_allclose(uv, _forward(cam, CENTRES), rtol=0, atol=1e-6)
    np.testing.assert_allclose(uv, cam.project(CENTRES), rtol=0, atol=1e-6)
    assert np.abs(uv - cam.pinhole().project(CENTRES)).max() > 2.0  # the lens matters here


@pytest.mark.parametrize("lens", range(len(LENSES)))
def test_silhouette_area_matches_a_brute_force_ray_count(lens: int) -> None:
    """Sample the image plane 20× per pixel around the silhouette; a sample is inside
    when its ray (the lens undone) meets the sphere."""
    cam = _camera(lens)
    uv, area = sphere_image(cam, CENTRES, RADIUS)
    n = 20
    for c, (u0, v0), a in zip(CENTRES, uv, area, strict=True):
        half = 3.0 * np.sqrt(a / np.pi) + 2
        s = (np.arange(int(2 * half * n)) + 0.5) / n - half
        uu, vv = np.meshgrid(u0 + s, v0 + s)
        d = cam.back_project(uu.ravel(), vv.ravel(), np.ones(uu.size))
        d /= np.linalg.norm(d, axis=1)[:, None]
        tc = d @ c
        hit = tc**2 - (c @ c - RADIUS**2) >= 0
        brute = hit.sum() / n**2
        assert abs(brute - a) / a < 0.01, (brute, a)


@pytest.mark.parametrize("lens", range(len(LENSES)))
def test_area_model_inverts_the_distorted_silhouette(lens: int) -> None:
    """The silhouette built independently: the pinhole's ellipse centre sent through the
    written-out lens model, its area times the lens's |det J| by finite differences."""
    cam = _camera(lens)
    pin = cam.pinhole()
    uvp, area_p = sphere_image(pin, CENTRES, RADIUS)
    x, y = (uvp[:, 0] - pin.cx) / pin.fx, (uvp[:, 1] - pin.cy) / pin.fy

    def lens_xy(x, y):
        uv = _forward(cam, np.stack([x, y, np.ones_like(x)], -1))
        return (uv[:, 0] - cam.cx) / cam.fx, (uv[:, 1] - cam.cy) / cam.fy

    h = 1e-6
    (a0, c0), (a1, c1) = lens_xy(x - h, y), lens_xy(x + h, y)
    (b0, d0), (b1, d1) = lens_xy(x, y - h), lens_xy(x, y + h)
    det = ((a1 - a0) * (d1 - d0) - (b1 - b0) * (c1 - c0)) / (2 * h) ** 2
    uv = _forward(cam, np.stack([x, y, np.ones_like(x)], -1))
    p = target_from_area_exact(cam, uv[:, 0], uv[:, 1], area_p * det, RADIUS)
    np.testing.assert_allclose(p, CENTRES, rtol=1e-6, atol=1e-6)
    uv2, area2 = sphere_image(cam, CENTRES, RADIUS)
    np.testing.assert_allclose(uv2, uv, rtol=0, atol=1e-8)
    np.testing.assert_allclose(area2, area_p * det, rtol=1e-7)
    d = centre_direction(cam, uv[:, 0], uv[:, 1], (RADIUS / np.linalg.norm(CENTRES, axis=1))**2)
    np.testing.assert_allclose(d, CENTRES / np.linalg.norm(CENTRES, axis=1)[:, None],
                               atol=1e-7)


def _depth_image(cam: DistortedCamera, c: np.ndarray) -> np.ndarray:
    """Depth (m, along z) of each pixel's ray (the lens undone by the ray table) where it
    meets the sphere at ``c``; 3 m (a wall) elsewhere."""
    d = np.concatenate([cam.rays, np.ones((cam.height, cam.width, 1))], -1)
    a = np.einsum("hwi,hwi->hw", d, d)
    b = d @ c
    disc = b**2 - a * (c @ c - RADIUS**2)
    t = (b - np.sqrt(np.maximum(disc, 0.0))) / a
    return np.where(disc >= 0, t, 3.0)


@pytest.mark.parametrize("lens", range(len(LENSES)))
@pytest.mark.parametrize("baseline", [0.0, 0.025])
def test_depth_fix_finds_the_centre_through_the_lens(lens: int, baseline: float) -> None:
    """RGB and depth cameras with the same lens, the depth one ``baseline`` m along the
    RGB x axis (T_cd: the depth frame in the RGB frame)."""
    cam = _camera(lens)
    T_cd = np.eye(4)
    T_cd[0, 3] = baseline
    for c in CENTRES:
        depth = _depth_image(cam, c - T_cd[:3, 3])
        (uv,), (area,) = sphere_image(cam, c[None], RADIUS)
        fix = target_from_depth(depth, cam, cam, T_cd, float(uv[0]), float(uv[1]),
                                float(area), RADIUS, axial_sigma=(1e-4, 0.0))
        assert fix.ok, fix.reason
        np.testing.assert_allclose(fix.p_cam, c, atol=1e-3)
