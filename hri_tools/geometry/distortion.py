"""Lens distortion as ROS and OpenCV model it, and the camera that undoes it by a ray table.

The dissertation's camera is a pinhole (4.1); real drivers publish a distortion in
``sensor_msgs/CameraInfo``. This module follows the ROS/OpenCV model (method.md has no
distortion equation): a point at normalized undistorted coordinates (x, y) = (X/Z, Y/Z)
in the optical frame is seen at the normalized distorted coordinates

    r² = x² + y²,  g = (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)
    x_d = x g + 2 p1 x y + p2 (r² + 2 x²)
    y_d = y g + p1 (r² + 2 y²) + 2 p2 x y

and at pixel u = f s_x x_d + c_x, v = f s_y y_d + c_y (K of the CameraInfo).
``plumb_bob`` has D = (k1, k2, p1, p2, k3) (k4 = k5 = k6 = 0); ``rational_polynomial``
has D = (k1, k2, p1, p2, k3, k4, k5, k6). (ROS calls p1, p2 t1, t2.)

ROS semantics: K and D describe the *raw* image, the one whose pixels are distorted;
P describes the rectified image (``image_rect``, made by image_proc), which is a
pinhole with no distortion. A depth image is read here as the raw image of its
CameraInfo: each pixel's ray is undistorted once per camera (a table of x/z, y/z per
pixel centre, :attr:`DistortedCamera.rays`), so back-projection stays one multiply per
coordinate.

The inverse is taken on the model's first branch only: the radial part r g(r) rises
from r = 0 up to the *fold radius* r_f, the first r where d(r g)/dr ≤ 0 or g's
denominator reaches 0 (:func:`fold_radius`); beyond it a polynomial or rational model
may rise again, and a second solution there is not the lens's. A pixel with no
solution inside r_f (and, for the tangential terms, no positive Jacobian determinant
at it) has no ray: NaN in the table, counted by :attr:`DistortedCamera.n_invalid_rays`
and reported by :func:`lens_summary`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any

import numpy as np
from numpy.polynomial import Polynomial
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.camera import PinholeCamera

Array = NDArray[np.float64]

#: the known models and how many coefficients each takes
MODELS: dict[str, int] = {"plumb_bob": 5, "rational_polynomial": 8}
#: normalized-coordinate residual |distort(x) − x_d| (∞-norm) an inverse must reach:
#: 1e-10 is below 1e-7 px for any focal length under 1000 px
RESIDUAL_TOL = 1e-10
MAX_ITER = 50


class DistortionError(ValueError):
    """A distortion model or coefficient vector that cannot be used (``.model``)."""

    def __init__(self, model: str, detail: str) -> None:
        super().__init__(f"distortion model {model!r}: {detail}")
        self.model = model
        self.detail = detail


def coefficients(model: str, d: ArrayLike) -> Array:
    """The 8 coefficients (k1, k2, p1, p2, k3, k4, k5, k6) of ``model`` with D = ``d``
    (a shorter D is padded with zeros, as OpenCV does; extra entries must be 0)."""
    if model not in MODELS:
        raise DistortionError(model, f"not supported (known: {', '.join(MODELS)})")
    c = np.asarray(d, dtype=float).reshape(-1)
    n = MODELS[model]
    if c.size > n and np.any(c[n:] != 0):
        raise DistortionError(model, f"takes {n} coefficients, got {c.size} with "
                                     f"non-zero ones beyond the {n}th")
    if not np.all(np.isfinite(c)):
        raise DistortionError(model, f"coefficients are not finite: {c.tolist()}")
    out = np.zeros(8)
    out[:min(n, c.size)] = c[:n]
    return out


def distort(x: ArrayLike, y: ArrayLike, k: Array) -> tuple[Array, Array]:
    """The ROS/OpenCV forward model (module doc): normalized undistorted (x, y) →
    normalized distorted (x_d, y_d); ``k`` from :func:`coefficients`."""
    xd, yd, _ = _forward(np.asarray(x, dtype=float), np.asarray(y, dtype=float), k, False)
    return xd, yd


def _forward(x: Array, y: Array, k: Array, jac: bool
             ) -> tuple[Array, Array, tuple[Array, Array, Array, Array, Array] | None]:
    """Forward model, and with ``jac`` its Jacobian (dxd/dx, dxd/dy, dyd/dx, dyd/dy)
    and the rational denominator."""
    k1, k2, p1, p2, k3, k4, k5, k6 = k
    r2 = x * x + y * y
    num = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6))
    g = num / den
    xy = x * y
    xd = x * g + 2.0 * p1 * xy + p2 * (r2 + 2.0 * x * x)
    yd = y * g + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * xy
    if not jac:
        return xd, yd, None
    dnum = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)
    dden = k4 + r2 * (2.0 * k5 + 3.0 * k6 * r2)
    dg = (dnum * den - num * dden) / (den * den)  # dg/d(r²)
    a = g + 2.0 * x * x * dg + 2.0 * p1 * y + 6.0 * p2 * x
    b = 2.0 * xy * dg + 2.0 * p1 * x + 2.0 * p2 * y
    d = g + 2.0 * y * y * dg + 6.0 * p1 * y + 2.0 * p2 * x
    return xd, yd, (a, b, b, d, den)


def jacobian(x: ArrayLike, y: ArrayLike, k: Array) -> Array:
    """d(x_d, y_d)/d(x, y) of :func:`distort`, (..., 2, 2)."""
    _, _, j = _forward(np.asarray(x, dtype=float), np.asarray(y, dtype=float), k, True)
    assert j is not None
    return np.stack([np.stack([j[0], j[1]], -1), np.stack([j[2], j[3]], -1)], -2)


def fold_radius(k: Array) -> float:
    """The radius r_f (normalized, undistorted) where the radial part of the model folds
    (module doc): the first r > 0 with d(r g(r))/dr ≤ 0, or with g's denominator 0;
    ``inf`` when there is none. With s = r², N(s) and D(s) g's numerator and
    denominator, d(r g)/dr = (N D + 2 s (N′ D − N D′)) / D², so r_f² is the smallest
    positive real root of that numerator or of D. ``k`` from :func:`coefficients`."""
    k1, k2, _, _, k3, k4, k5, k6 = (float(c) for c in k)
    num = Polynomial([1.0, k1, k2, k3])
    den = Polynomial([1.0, k4, k5, k6])
    slope = num * den + 2.0 * Polynomial([0.0, 1.0]) * (num.deriv() * den - num * den.deriv())
    s_fold = np.inf
    for poly in (slope, den):
        c = poly.trim().coef
        if c.size < 2:  # a constant (1): never 0
            continue
        roots = np.roots(c[::-1])
        # real within the root finder's accuracy (a double root, where the slope only
        # touches 0, comes out as a pair with an imaginary part of ~√eps)
        real = roots.real[(np.abs(roots.imag) <= 1e-6 * np.abs(roots)) & (roots.real > 0)]
        if real.size:
            s_fold = min(s_fold, float(real.min()))
    return float(np.sqrt(s_fold))


def undistort(xd: ArrayLike, yd: ArrayLike, k: Array, *, tol: float = RESIDUAL_TOL,
              max_iter: int = MAX_ITER, r_fold: float | None = None
              ) -> tuple[Array, Array, NDArray[np.bool_]]:
    """Inverse of :func:`distort` by Newton's method from (x, y) = (x_d, y_d), kept
    inside the fold radius ``r_fold`` (:func:`fold_radius` of ``k`` when None).

    Returns (x, y, ok): ``ok`` where the residual ‖distort(x, y) − (x_d, y_d)‖∞ ≤ ``tol``
    at a solution on the model's first branch: its radius below ``r_fold`` (where the
    radial part still rises: a model that rises again beyond its fold gives no second
    solution), the Jacobian determinant and rational denominator > 0 (for the
    tangential terms); x and y are NaN where not ``ok``.
    """
    r_max = fold_radius(k) if r_fold is None else float(r_fold)
    # iterates are held just inside the fold radius (there d(r g)/dr is still > 0)
    r_keep = r_max * (1.0 - 1e-9)
    xd = np.asarray(xd, dtype=float)
    yd = np.asarray(yd, dtype=float)
    x, y = _inside(xd.copy(), yd.copy(), r_keep)
    for _ in range(max_iter):
        fx, fy, j = _forward(x, y, k, True)
        assert j is not None
        a, b, c, d, _ = j
        ex, ey = xd - fx, yd - fy
        if np.all(np.maximum(np.abs(ex), np.abs(ey)) <= tol * 1e-3):
            break
        det = a * d - b * c
        with np.errstate(divide="ignore", invalid="ignore"):
            step_x = (d * ex - b * ey) / det
            step_y = (a * ey - c * ex) / det
        step_x = np.where(np.isfinite(step_x), step_x, 0.0)
        step_y = np.where(np.isfinite(step_y), step_y, 0.0)
        # a damped step where a full one would jump far (keeps to the near branch)
        s = np.minimum(1.0, 0.5 / np.maximum(np.hypot(step_x, step_y), 1e-300))
        x, y = _inside(x + s * step_x, y + s * step_y, r_keep)
    fx, fy, j = _forward(x, y, k, True)
    assert j is not None
    a, b, c, d, den = j
    res = np.maximum(np.abs(xd - fx), np.abs(yd - fy))
    ok = ((res <= tol) & (a * d - b * c > 0) & (den > 0) & (np.hypot(x, y) < r_max)
          & np.isfinite(x) & np.isfinite(y))
    return np.where(ok, x, np.nan), np.where(ok, y, np.nan), ok


def _inside(x: Array, y: Array, r_keep: float) -> tuple[Array, Array]:
    """(x, y) scaled radially onto the disc of radius ``r_keep`` where outside it."""
    if not np.isfinite(r_keep):
        return x, y
    r = np.hypot(x, y)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(r > r_keep, r_keep / r, 1.0)
    return x * f, y * f


@dataclass(frozen=True)
class DistortedCamera(PinholeCamera):
    """A pinhole K with a ROS/OpenCV lens distortion, undone per pixel by a ray table.

    K = (f s_x, f s_y, c_x, c_y) (px) is the raw image's; ``model`` (``plumb_bob`` or
    ``rational_polynomial``) with coefficients ``d`` (module doc). Projection applies
    the distortion; back-projection undoes it, per pixel through :attr:`rays`."""

    model: str = "plumb_bob"
    d: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "d", tuple(float(c) for c in self.d))
        coefficients(self.model, self.d)  # raises DistortionError

    @property
    def distorted(self) -> bool:
        """True: the pixels are not those of a pinhole."""
        return True

    @cached_property
    def k(self) -> Array:
        """The 8 coefficients (k1, k2, p1, p2, k3, k4, k5, k6)."""
        return coefficients(self.model, self.d)

    @property
    def rays(self) -> Array:
        """(H, W, 2) undistorted normalized coordinates (x/z, y/z) of each pixel centre,
        computed once per camera (:func:`undistort`); NaN where the model has no
        inverse (a pixel beyond the radius where the model folds back: its depth is
        no reading). Read-only."""
        return _ray_table(self)

    @cached_property
    def fold_radius(self) -> float:
        """Where the radial part of the lens folds (:func:`fold_radius`; normalized
        undistorted radius, ``inf``: never); no ray lies beyond it."""
        return fold_radius(self.k)

    @cached_property
    def n_invalid_rays(self) -> int:
        """Pixels whose ray could not be undistorted (NaN in :attr:`rays`): their depth
        is no reading. :func:`lens_summary` reports it."""
        return int(np.isnan(self.rays[..., 0]).sum())

    @cached_property
    def ray_bounds(self) -> tuple[Array, Array, Array, Array]:
        """Bounds of the rays per image column and row, for conservative image windows:
        ``xa[u]`` = max of x/z over the columns ≤ u, ``xb[u]`` = min of x/z over the
        columns ≥ u (both non-decreasing), and ``ya``, ``yb`` the same for y/z by rows.
        A pixel whose x/z lies in [t0, t1] has a column u with xa[u] ≥ t0 and
        xb[u] ≤ t1."""
        x, y = self.rays[..., 0], self.rays[..., 1]
        with np.errstate(invalid="ignore"):
            xmax = np.where(np.isnan(x), -np.inf, x).max(axis=0)
            xmin = np.where(np.isnan(x), np.inf, x).min(axis=0)
            ymax = np.where(np.isnan(y), -np.inf, y).max(axis=1)
            ymin = np.where(np.isnan(y), np.inf, y).min(axis=1)
        return (np.maximum.accumulate(xmax), np.minimum.accumulate(xmin[::-1])[::-1].copy(),
                np.maximum.accumulate(ymax), np.minimum.accumulate(ymin[::-1])[::-1].copy())

    def scaled(self, width: int, height: int) -> DistortedCamera:
        """The same lens at another resolution (K scaled per axis, D unchanged: it acts
        on normalized coordinates)."""
        p = PinholeCamera.scaled(self, width, height)
        return DistortedCamera(p.width, p.height, p.fx, p.fy, p.cx, p.cy, self.model, self.d)

    def pinhole(self) -> PinholeCamera:
        """The same K without distortion."""
        return PinholeCamera(self.width, self.height, self.fx, self.fy, self.cx, self.cy)

    def project(self, points: ArrayLike) -> Array:
        """Camera-frame points (N, 3) to raw-image pixels (N, 2): the forward model
        (module doc), then u = f s_x x_d + c_x, v = f s_y y_d + c_y."""
        P = np.asarray(points, dtype=float)
        xd, yd = distort(P[..., 0] / P[..., 2], P[..., 1] / P[..., 2], self.k)
        return np.stack([self.fx * xd + self.cx, self.fy * yd + self.cy], -1)

    def back_project(self, u: ArrayLike, v: ArrayLike, z: ArrayLike) -> Array:
        """Raw-image pixels with depth z (m, along the optical axis) to camera-frame
        points: (x, y) = undistort((u − c_x)/(f s_x), (v − c_y)/(f s_y)), p = z (x, y, 1);
        NaN where the model has no inverse."""
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        z = np.asarray(z, dtype=float)
        x, y, _ = undistort((u - self.cx) / self.fx, (v - self.cy) / self.fy, self.k,
                            r_fold=self.fold_radius)
        return np.stack([x * z, y * z, z], -1)


@lru_cache(maxsize=8)
def _ray_table(camera: DistortedCamera) -> Array:
    """The ray table of :attr:`DistortedCamera.rays`, shared by equal cameras."""
    v, u = np.mgrid[0:camera.height, 0:camera.width].astype(float)
    x, y, _ = undistort((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, camera.k,
                        r_fold=camera.fold_radius)
    out = np.ascontiguousarray(np.stack([x, y], -1))
    out.flags.writeable = False
    return out


def camera_with_distortion(camera: PinholeCamera, model: str, d: ArrayLike
                           ) -> PinholeCamera:
    """``camera`` itself when D is all zero, else a :class:`DistortedCamera` with
    ``model`` and D (:class:`DistortionError` for an unknown model with D ≠ 0)."""
    c = np.asarray(d, dtype=float).reshape(-1)
    if c.size == 0 or (np.all(c == 0) and np.all(np.isfinite(c))):
        return camera
    return DistortedCamera(camera.width, camera.height, camera.fx, camera.fy, camera.cx,
                           camera.cy, model, tuple(c.tolist()))


def lens_summary(camera: PinholeCamera) -> dict[str, Any]:
    """What a camera's lens does to its pixels, for a command's summary: the image size
    (px), the distortion model ("none" for a pinhole) and D, the fold radius
    (normalized; None: no fold) and ``invalid_rays``, the pixels with no undistorted
    ray (their depth is read as no reading; 0 for a pinhole)."""
    out: dict[str, Any] = {"width": camera.width, "height": camera.height,
                           "distortion": "none", "d": [], "fold_radius": None,
                           "invalid_rays": 0}
    if isinstance(camera, DistortedCamera):
        r = camera.fold_radius
        out.update(distortion=camera.model, d=list(camera.d),
                   fold_radius=r if np.isfinite(r) else None,
                   invalid_rays=camera.n_invalid_rays)
    return out


def lens_note(camera: PinholeCamera, topic: str) -> str | None:
    """The one-line note a command shows when pixels of ``topic``'s camera have no
    undistorted ray (:func:`lens_summary`), else None."""
    lens = lens_summary(camera)
    n = lens["invalid_rays"]
    if not n:
        return None
    fold = lens["fold_radius"]
    where = f"beyond the fold at r = {fold:.4g}" if fold is not None else "no inverse"
    return (f"{n} of {lens['width'] * lens['height']} pixels of {topic} have no ray "
            f"({lens['distortion']} {where}): their depth is read as no reading")
