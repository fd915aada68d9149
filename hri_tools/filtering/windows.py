"""Image windows of shapes: the pixels whose ray can meet a shape (fast path).

A point of an organised cloud lies on its pixel's ray, so it can be inside a shape
only if the pixel is inside the shape's projection. The window is the pixel range of
the projection of the shape's axis-aligned box in the depth optical frame, with z
clipped to the working range, padded by a margin in metres and one pixel on each
side: conservative, so testing only its pixels gives exactly the full result.

For a pinhole camera the box's range of x/z maps to columns by u = f s_x x/z + c_x
(and y/z to rows). A distorted camera has no such formula; its per-column and per-row
bounds of the ray table (:attr:`DistortedCamera.ray_bounds`) give the first and last
columns (rows) holding any pixel whose undistorted ray has x/z (y/z) in the box's
range: a binary search each, exact per axis, so the window is as conservative as
the pinhole one (a curved lens can make it a few pixels wider than needed).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hri_tools.geometry.camera import PinholeCamera

Array = NDArray[np.float64]

EPS = 1e-6  # m added around every box (far above rounding of the cloud)
NO_BOUNDS = np.zeros(0)  # a pinhole camera's ray bounds: none (the formula is used)


def ray_bounds(camera: PinholeCamera) -> tuple[Array, Array, Array, Array]:
    """The per-column and per-row ray bounds of a distorted camera (xa, xb, ya, yb of
    :attr:`DistortedCamera.ray_bounds`); empty arrays for a pinhole camera."""
    if camera.distorted:
        return camera.ray_bounds  # type: ignore[attr-defined, no-any-return]
    return NO_BOUNDS, NO_BOUNDS, NO_BOUNDS, NO_BOUNDS


@njit(inline="always")
def _axis_range(a0: float, a1: float, z0: float, z1: float, f: float, c: float,
                n: int) -> tuple[int, int]:
    tmin = min(a0 / z0, a0 / z1)
    tmax = max(a1 / z0, a1 / z1)
    lo = np.floor(min(max(f * tmin + c, -2.0), n + 2.0)) - 1
    hi = np.ceil(min(max(f * tmax + c, -2.0), n + 2.0)) + 2
    return int(min(max(lo, 0), n)), int(min(max(hi, 0), n))


@njit(inline="always")
def _table_range(a0: float, a1: float, z0: float, z1: float, amax, amin,
                 n: int) -> tuple[int, int]:
    """[first, last + 1) of the columns (rows) with a ray whose x/z (y/z) can lie in
    the box's range, one pixel added each side; ``amax``/``amin``: the running
    bounds of :func:`ray_bounds`."""
    tmin = min(a0 / z0, a0 / z1)
    tmax = max(a1 / z0, a1 / z1)
    lo = np.searchsorted(amax, tmin, side="left") - 1
    hi = np.searchsorted(amin, tmax, side="right") + 1
    return int(min(max(lo, 0), n)), int(min(max(hi, 0), n))


@njit(inline="always")
def window(lo, hi, fx, fy, cx, cy, width, height, zmin, zmax, eps, bounds, out):
    """The window [u0, u1, v0, v1) of one box (lo, hi) in the camera frame, into
    ``out`` (zeros when empty); ``bounds``: :func:`ray_bounds` (empty: the pinhole
    formula)."""
    x0 = lo[0] - eps
    y0 = lo[1] - eps
    x1 = hi[0] + eps
    y1 = hi[1] + eps
    z0 = max(lo[2] - eps, zmin - eps)
    z1 = min(hi[2] + eps, zmax + eps)
    out[:] = 0
    if not (z0 <= z1 and x0 <= x1 and y0 <= y1 and lo[2] - eps <= hi[2] + eps):
        return
    if bounds[0].shape[0] == 0:
        u0, u1 = _axis_range(x0, x1, z0, z1, fx, cx, width)
        v0, v1 = _axis_range(y0, y1, z0, z1, fy, cy, height)
    else:
        u0, u1 = _table_range(x0, x1, z0, z1, bounds[0], bounds[1], width)
        v0, v1 = _table_range(y0, y1, z0, z1, bounds[2], bounds[3], height)
    if u0 < u1 and v0 < v1:
        out[0] = u0
        out[1] = u1
        out[2] = v0
        out[3] = v1


@njit(cache=True)
def _windows(lo, hi, fx, fy, cx, cy, width, height, zmin, zmax, eps, bounds, out):
    for s in range(lo.shape[0]):
        window(lo[s], hi[s], fx, fy, cx, cy, width, height, zmin, zmax, eps, bounds, out[s])


def pixel_windows(lo: Array, hi: Array, camera: PinholeCamera, zmin: float,
                  zmax: float) -> NDArray[np.int64]:
    """Half-open windows (S, 4) = [u0, u1, v0, v1) of boxes (lo, hi) given in the
    camera frame; an empty window has u0 = u1 = v0 = v1 = 0. Compiled."""
    lo = np.ascontiguousarray(lo, dtype=float)
    hi = np.ascontiguousarray(hi, dtype=float)
    out = np.empty((lo.shape[0], 4), dtype=np.int64)
    _windows(lo, hi, float(camera.fx), float(camera.fy), float(camera.cx), float(camera.cy),
             int(camera.width), int(camera.height), float(zmin), float(zmax), EPS,
             ray_bounds(camera), out)
    return out
