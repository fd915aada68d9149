"""Image windows of shapes: the pixels whose ray can meet a shape (fast path).

A point of an organised cloud lies on its pixel's ray, so it can be inside a shape
only if the pixel is inside the shape's projection. The window is the pixel range of
the projection of the shape's axis-aligned box in the depth optical frame, with z
clipped to the working range, padded by a margin in metres and one pixel on each
side: conservative, so testing only its pixels gives exactly the full result.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hri_tools.geometry.camera import PinholeCamera

Array = NDArray[np.float64]

EPS = 1e-6  # m added around every box (far above rounding of the cloud)


@njit(inline="always")
def _axis_range(a0: float, a1: float, z0: float, z1: float, f: float, c: float,
                n: int) -> tuple[int, int]:
    tmin = min(a0 / z0, a0 / z1)
    tmax = max(a1 / z0, a1 / z1)
    lo = np.floor(min(max(f * tmin + c, -2.0), n + 2.0)) - 1
    hi = np.ceil(min(max(f * tmax + c, -2.0), n + 2.0)) + 2
    return int(min(max(lo, 0), n)), int(min(max(hi, 0), n))


@njit(inline="always")
def window(lo, hi, fx, fy, cx, cy, width, height, zmin, zmax, eps, out):
    """The window [u0, u1, v0, v1) of one box (lo, hi) in the camera frame, into
    ``out`` (zeros when empty)."""
    x0 = lo[0] - eps
    y0 = lo[1] - eps
    x1 = hi[0] + eps
    y1 = hi[1] + eps
    z0 = max(lo[2] - eps, zmin - eps)
    z1 = min(hi[2] + eps, zmax + eps)
    out[:] = 0
    if not (z0 <= z1 and x0 <= x1 and y0 <= y1 and lo[2] - eps <= hi[2] + eps):
        return
    u0, u1 = _axis_range(x0, x1, z0, z1, fx, cx, width)
    v0, v1 = _axis_range(y0, y1, z0, z1, fy, cy, height)
    if u0 < u1 and v0 < v1:
        out[0] = u0
        out[1] = u1
        out[2] = v0
        out[3] = v1


@njit(cache=True)
def _windows(lo, hi, fx, fy, cx, cy, width, height, zmin, zmax, eps, out):
    for s in range(lo.shape[0]):
        window(lo[s], hi[s], fx, fy, cx, cy, width, height, zmin, zmax, eps, out[s])


def pixel_windows(lo: Array, hi: Array, camera: PinholeCamera, zmin: float,
                  zmax: float) -> NDArray[np.int64]:
    """Half-open windows (S, 4) = [u0, u1, v0, v1) of boxes (lo, hi) given in the
    camera frame; an empty window has u0 = u1 = v0 = v1 = 0. Compiled."""
    lo = np.ascontiguousarray(lo, dtype=float)
    hi = np.ascontiguousarray(hi, dtype=float)
    out = np.empty((lo.shape[0], 4), dtype=np.int64)
    _windows(lo, hi, float(camera.fx), float(camera.fy), float(camera.cx), float(camera.cy),
             int(camera.width), int(camera.height), float(zmin), float(zmax), EPS, out)
    return out
