"""Synthetic images of the calibration target for the tests: exact ray-cast spheres."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hri_tools.geometry.camera import PinholeCamera

RGB = PinholeCamera(320, 240, 262.5, 262.5, 159.75, 119.75)
DEPTH = PinholeCamera(320, 240, 287.9, 287.9, 157.25, 117.75)
RADIUS = 0.04


def _rays(cam: PinholeCamera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    vv, uu = np.mgrid[0:cam.height, 0:cam.width]
    d = np.stack([(uu - cam.cx) / cam.fx, (vv - cam.cy) / cam.fy, np.ones(uu.shape)], -1)
    return uu, vv, d


def sphere_mask(cam: PinholeCamera, centre: np.ndarray, radius: float = RADIUS) -> np.ndarray:
    """Pixels whose centre ray hits the sphere."""
    _, _, d = _rays(cam)
    c = np.asarray(centre, dtype=float)
    D2 = c @ c
    dc = d @ c
    return (dc > 0) & (dc**2 >= (1.0 - radius**2 / D2) * np.sum(d * d, -1) * D2)


def render_rgb(centre: np.ndarray, radius: float = RADIUS, cam: PinholeCamera = RGB,
               hide: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
               colour: tuple[int, int, int] = (200, 20, 20)) -> np.ndarray:
    """(H, W, 3) uint8 image: grey background, the target disc in ``colour``; pixels
    where ``hide(u, v)`` is True show the background (an occluder)."""
    img = np.full((cam.height, cam.width, 3), 90, dtype=np.uint8)
    m = sphere_mask(cam, centre, radius)
    if hide is not None:
        uu, vv, _ = _rays(cam)
        m &= ~hide(uu, vv)
    img[m] = colour
    return img


def render_depth(centre_d: np.ndarray, radius: float = RADIUS, cam: PinholeCamera = DEPTH,
                 background: float = 3.8, sigma: float = 0.0,
                 rng: np.random.Generator | None = None) -> np.ndarray:
    """(H, W) depth (m) of a sphere (depth-frame centre) before a flat wall."""
    _, _, d = _rays(cam)
    c = np.asarray(centre_d, dtype=float)
    # ray x = t d, ‖t d − c‖ = r → t² d·d − 2 t d·c + c·c − r² = 0, z = t
    a = np.sum(d * d, -1)
    b = d @ c
    disc = b**2 - a * (c @ c - radius**2)
    t = np.where(disc >= 0, (b - np.sqrt(np.maximum(disc, 0.0))) / a, np.inf)
    z = np.where(np.isfinite(t), t, background)
    if sigma > 0:
        assert rng is not None
        z = z + rng.normal(0.0, sigma, z.shape)
    return z
