"""Camera-frame target position from an RGB detection: the area model (4.3)-(4.5)
and the depth-image model (depth at the centroid, radius-corrected, through T_cd).

All positions are of the target sphere's *centre*, in the RGB optical frame
(REP 103), in metres. Pixel (u, v) = (column, row) as in :class:`PinholeCamera`.

A camera with lens distortion (:class:`~hri_tools.geometry.distortion.DistortedCamera`)
is taken as it is: pixels become rays through its ``back_project`` and points pixels
through its ``project``; areas in pixels scale by the lens's local area magnification
|det J| (J = ∂(x_d, y_d)/∂(x, y), 1 on the optical axis and for a pinhole) at the
silhouette's centre, which is exact to first order in the silhouette's size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.distortion import DistortedCamera, jacobian
from hri_tools.geometry.transforms import invert

Array = NDArray[np.float64]


@dataclass(frozen=True)
class AreaReference:
    """Reference pair of (4.4): area ``area_px`` (px²) seen at depth ``depth_m`` (m)."""

    area_px: float
    depth_m: float


def reference_from_radius(camera: PinholeCamera, radius: float,
                          depth: float = 1.0) -> AreaReference:
    """Reference (a_v0, z_c0) of (4.4) from the target radius and intrinsics (4.1).

    a_v0 = π f s_x f s_y r² / z_c0², the image area of a sphere of radius r on the
    optical axis at depth z_c0 when r ≪ z_c0. With it, (4.4) reads
    z_c = r (π f s_x f s_y / a_v)^½ for any z_c0.
    """
    if radius <= 0 or depth <= 0:
        raise ValueError("radius and depth must be positive")
    px2 = camera.fx * camera.fy * float(_lens_area(camera, np.zeros(1), np.zeros(1))[0])
    return AreaReference(float(np.pi * px2 * radius**2 / depth**2), float(depth))


def _normalized(camera: PinholeCamera, u: ArrayLike, v: ArrayLike) -> tuple[Array, Array]:
    """Undistorted normalized coordinates (x/z, y/z) of pixels (u, v) (px), through
    ``camera.back_project`` at z = 1 (NaN where a lens model has no inverse)."""
    u = np.asarray(u, dtype=float)
    p = camera.back_project(u, v, np.ones_like(u))
    return p[..., 0], p[..., 1]


def _lens_area(camera: PinholeCamera, x: Array, y: Array) -> Array:
    """Local area magnification |det ∂(x_d, y_d)/∂(x, y)| of the lens at normalized
    undistorted (x, y) (1 for a pinhole): image areas in px² are f s_x f s_y times it
    times the normalized area."""
    if isinstance(camera, DistortedCamera):
        return np.abs(np.linalg.det(jacobian(x, y, camera.k)))
    return np.ones(np.shape(x))


def depth_from_area(area: ArrayLike, reference: AreaReference) -> Array:
    """z_c = z_c0 (a_v0 / a_v)^½, eq. (4.4) (integral of (4.3))."""
    a = np.asarray(area, dtype=float)
    return reference.depth_m * np.sqrt(reference.area_px / a)


def target_from_area(camera: PinholeCamera, u: ArrayLike, v: ArrayLike, area: ArrayLike,
                     reference: AreaReference) -> Array:
    """Camera-frame target (N, 3) by (4.4)-(4.5): x_c = (x_v − c_x) z_c / f s_x, ..."""
    z = depth_from_area(area, reference)
    return camera.back_project(u, v, z)


# ----------------------------------------------------------------- exact sphere
def sphere_image(camera: PinholeCamera, centre: ArrayLike, radius: float) -> tuple[Array, Array]:
    """Exact silhouette of a sphere: ellipse centre (u, v) (px) and area (px²).

    The tangent cone has half-angle α, sin α = r/D; its axis makes the angle θ
    with the optical axis. In normalised coordinates the ellipse centre lies at
    radial distance sinθ cosθ / (cos²θ − sin²α) and its area is
    π cosα sin²α / (cos²θ − sin²α)^{3/2}; pixels scale areas by f s_x f s_y (times the
    lens's |det J| at the centre, module doc). The centre goes to pixels through
    ``camera.project``. ``centre``: (N, 3) camera frame (m); ``radius`` (m).
    """
    c = np.atleast_2d(np.asarray(centre, dtype=float))
    D = np.linalg.norm(c, axis=1)
    s2a = (radius / D) ** 2
    cos_t = c[:, 2] / D
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    den = cos_t**2 - s2a
    rho = sin_t * cos_t / den
    lateral = np.linalg.norm(c[:, :2], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        e = np.where(lateral[:, None] > 0, c[:, :2] / lateral[:, None], 0.0)
    xc, yc = rho * e[:, 0], rho * e[:, 1]
    uv = camera.project(np.stack([xc, yc, np.ones_like(xc)], 1))
    area = np.pi * np.sqrt(1.0 - s2a) * s2a / den**1.5 * camera.fx * camera.fy \
        * _lens_area(camera, xc, yc)
    return uv, area


def _tan_theta(rho: Array, s2a: Array) -> Array:
    """Solve ρ₀ = sinθ cosθ/(cos²θ − sin²α) for tanθ (ρ₀ S t² + t − ρ₀(1 − S) = 0)."""
    k = rho * s2a
    safe = np.where(k > 1e-15, k, 1.0)
    t = np.where(k > 1e-15,
                 (-1.0 + np.sqrt(1.0 + 4.0 * k * (1.0 - s2a) * rho)) / (2.0 * safe),
                 rho * (1.0 - s2a))
    return t


def centre_direction(camera: PinholeCamera, u: ArrayLike, v: ArrayLike,
                     sin2_alpha: ArrayLike) -> Array:
    """Unit direction (N, 3) of the sphere centre from the silhouette centroid.

    Undoes the outward shift of the ellipse centre (see :func:`sphere_image`);
    ``sin2_alpha`` = (r/D)², 0 for the plain pixel ray. ``u``, ``v`` (px) become rays
    through ``camera.back_project``.
    """
    x, y = _normalized(camera, u, v)
    rho = np.hypot(x, y)
    t = _tan_theta(rho, np.asarray(sin2_alpha, dtype=float))
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(rho > 0, t / rho, 1.0)
    d = np.stack([x * scale, y * scale, np.ones_like(x)], -1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def target_from_area_exact(camera: PinholeCamera, u: ArrayLike, v: ArrayLike, area: ArrayLike,
                           radius: float, iterations: int = 20) -> Array:
    """Camera-frame target (N, 3) by inverting :func:`sphere_image` exactly.

    Unlike (4.4), it accounts for the silhouette growing off-axis (area ∝ 1/cosθ)
    and for the centroid's outward shift. Fixed-point iteration on (θ, sin²α).
    """
    u = np.atleast_1d(np.asarray(u, dtype=float))
    v = np.atleast_1d(np.asarray(v, dtype=float))
    x, y = _normalized(camera, u, v)
    a_n = np.atleast_1d(np.asarray(area, dtype=float)) / \
        (camera.fx * camera.fy * _lens_area(camera, x, y))
    rho = np.hypot(x, y)
    s2a = np.clip(a_n / np.pi, 0.0, 0.5)
    for _ in range(iterations):
        t = _tan_theta(rho, s2a)
        cos2 = 1.0 / (1.0 + t**2)
        s2a = np.clip(a_n * np.maximum(cos2 - s2a, 1e-12) ** 1.5 / (np.pi * np.sqrt(1.0 - s2a)),
                      1e-300, 0.5)
    d = centre_direction(camera, u, v, s2a)
    D = radius / np.sqrt(s2a)
    return d * D[:, None]


# ----------------------------------------------------------------- depth image
@dataclass(frozen=True)
class DepthFix:
    """Target centre from the depth image: ``p_cam`` (RGB frame, m), the 1σ of its
    distance along the RGB ray (m), the pixels used, or a rejection ``reason``."""

    p_cam: Array
    range_sigma: float
    n_pixels: int
    reason: str | None = None

    @property
    def ok(self) -> bool:
        """True when the fix was computed."""
        return self.reason is None


def _reject(reason: str) -> DepthFix:
    return DepthFix(np.full(3, np.nan), float("nan"), 0, reason)


def _median(x: Array) -> float:
    """``np.median`` of a 1-D array, the same float (the middle of the sorted values, or
    the mean of the two middle ones; NaN if any is NaN) without its general machinery
    (a fit takes about 46 of them per frame)."""
    s = np.sort(x)
    n = len(s)
    if n == 0 or s[-1] != s[-1]:  # empty, or a NaN (sorted last)
        return float("nan")
    h = n // 2
    return float(s[h]) if n % 2 else float((s[h - 1] + s[h]) / 2.0)


def target_from_depth(depth: ArrayLike, depth_camera: PinholeCamera, rgb_camera: PinholeCamera,
                      T_cd: ArrayLike, u: float, v: float, area: float, radius: float, *,
                      axial_sigma: tuple[float, float] = (0.0012, 0.0019),
                      window: float = 0.8, iterations: int = 3,
                      max_disagreement: float = 0.15,
                      area_guess: ArrayLike | None = None) -> DepthFix:
    """Target centre from the depth image at the centroid, corrected by the radius.

    The centre lies on the RGB centroid's ray, p_c = λ d̂ (d̂ from
    :func:`centre_direction`). Its image in the depth camera is p_d = T_cd⁻¹ p_c
    (T_cd: pose of the depth frame in the RGB frame, (4.10)-(4.11)). Depth
    pixels within ``window`` × the apparent radius of that image are
    back-projected, (4.12), to surface points s_k, and λ minimises
    Σ (‖s_k − p_d(λ)‖ − r)² (Gauss-Newton, residuals over 3 robust σ trimmed):
    the sphere of known radius through the measured surface. ``depth`` is in
    metres, 0 = no reading. σ_z(z) = a + b (z − 0.4)² bounds the range σ below.
    Rejected (``depth_mismatch``) when the range differs from the area model's by
    more than ``max_disagreement`` (relative): the depth pixels are not the target.
    ``area_guess``: that area model's centre (:func:`target_from_area_exact` of this
    detection), when the caller computed it for many detections at once (the same
    floats); None: computed here.
    """
    img = np.asarray(depth, dtype=float)
    T_dc = invert(np.asarray(T_cd, dtype=float))
    R_dc, p_dc = T_dc[:3, :3], T_dc[:3, 3]
    p0 = (target_from_area_exact(rgb_camera, [u], [v], [area], radius)[0]
          if area_guess is None else np.asarray(area_guess, dtype=float))
    lam = float(np.linalg.norm(p0))
    if not np.isfinite(lam) or lam <= radius:
        return _reject("bad_area")
    lam_area = lam
    H, W = img.shape
    n_used = 0
    sigma = float("nan")
    for it in range(iterations):
        d_hat = centre_direction(rgb_camera, [u], [v], [(radius / lam) ** 2])[0]
        g = R_dc @ d_hat  # dc/dλ in the depth frame
        c = lam * g + p_dc
        if c[2] <= radius:
            return _reject("behind_depth_camera")
        ud, vd = (float(a) for a in depth_camera.project(c[None])[0])
        lens = float(_lens_area(depth_camera, c[:1] / c[2], c[1:2] / c[2])[0])
        rad_px = depth_camera.fx * radius / c[2] * np.sqrt(lens)
        reach = max(window * rad_px, 0.75)
        if not (np.isfinite(ud) and np.isfinite(vd) and np.isfinite(reach)):
            return _reject("outside_depth_image")
        u0, u1 = int(np.floor(ud - reach)), int(np.ceil(ud + reach))
        v0, v1 = int(np.floor(vd - reach)), int(np.ceil(vd + reach))
        if u0 < 0 or v0 < 0 or u1 >= W or v1 >= H:
            return _reject("outside_depth_image")
        vv, uu = np.mgrid[v0:v1 + 1, u0:u1 + 1]
        inside = (uu - ud) ** 2 + (vv - vd) ** 2 <= reach**2
        z = img[vv, uu]
        ok = inside & (z > 0) & np.isfinite(z)
        if not np.any(ok):
            return _reject("no_depth")
        zs = z[ok]
        if it == 0:
            # centre the search on the measured surface, not the area guess
            z_surf = _median(zs)
            lam = max((z_surf + radius - p_dc[2]) / g[2], radius * 1.01)
            c = lam * g + p_dc
        keep = np.abs(zs - (c[2] - radius)) < max(2.0 * radius, 0.1 * c[2])
        if not np.any(keep):
            return _reject("depth_mismatch")
        pts = depth_camera.back_project(uu[ok][keep], vv[ok][keep], zs[keep])
        pts = pts[np.isfinite(pts).all(axis=1)]  # a lens's pixels without a ray
        if len(pts) == 0:
            return _reject("no_depth")
        use = np.ones(len(pts), dtype=bool)
        for j in range(8):
            c = lam * g + p_dc
            diff = pts - c
            dist = np.linalg.norm(diff, axis=1)
            e = dist - radius
            jac = -(diff @ g) / np.maximum(dist, 1e-12)
            if j >= 3 and use.sum() > 5:
                med = _median(e[use])
                mad = 1.4826 * _median(np.abs(e[use] - med))
                use = np.abs(e - med) <= max(3.0 * mad, 1e-4)
            jj = float(jac[use] @ jac[use])
            if jj <= 0:
                return _reject("depth_mismatch")
            lam -= float(jac[use] @ e[use]) / jj
        c = lam * g + p_dc
        diff = pts - c
        dist = np.linalg.norm(diff, axis=1)
        e = (dist - radius)[use]
        jac = (-(diff @ g) / np.maximum(dist, 1e-12))[use]
        n_used = int(use.sum())
        z_c = float(c[2])
        model = (axial_sigma[0] + axial_sigma[1] * (z_c - 0.4) ** 2) / np.sqrt(n_used)
        fit = (float(np.sqrt(e @ e / (n_used - 1)) / np.sqrt(jac @ jac))
               if n_used >= 3 else 0.0)
        sigma = max(model, fit)
    if abs(lam - lam_area) > max_disagreement * lam_area:
        return _reject("depth_mismatch")
    d_hat = centre_direction(rgb_camera, [u], [v], [(radius / lam) ** 2])[0]
    return DepthFix(lam * d_hat, sigma, n_used)
