"""Image windows of shapes: the pixels whose ray can meet a shape (fast path).

A point of an organised cloud lies on its pixel's ray, so it can be inside a shape
only if the pixel is inside the shape's projection. The window is the pixel range of
the projection of the shape's axis-aligned box in the depth optical frame, with z
clipped to the working range, padded by a margin in metres and one pixel on each
side: conservative, so testing only its pixels gives exactly the full result.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hri_tools.geometry.camera import PinholeCamera

Array = NDArray[np.float64]

EPS = 1e-6  # m added around every box (far above rounding of the cloud)


def _axis_range(a0: Array, a1: Array, z0: Array, z1: Array, f: float, c: float,
                n: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    tmin = np.minimum(a0 / z0, a0 / z1)
    tmax = np.maximum(a1 / z0, a1 / z1)
    lo = np.floor(np.clip(f * tmin + c, -2.0, n + 2.0)) - 1
    hi = np.ceil(np.clip(f * tmax + c, -2.0, n + 2.0)) + 2
    return (np.clip(lo, 0, n).astype(np.int64), np.clip(hi, 0, n).astype(np.int64))


def pixel_windows(lo: Array, hi: Array, camera: PinholeCamera, zmin: float,
                  zmax: float) -> NDArray[np.int64]:
    """Half-open windows (S, 4) = [u0, u1, v0, v1) of boxes (lo, hi) given in the
    camera frame; an empty window has u0 = u1 = v0 = v1 = 0."""
    lo = np.asarray(lo, dtype=float) - EPS
    hi = np.asarray(hi, dtype=float) + EPS
    z0 = np.maximum(lo[:, 2], zmin - EPS)
    z1 = np.minimum(hi[:, 2], zmax + EPS)
    empty = ~((z0 <= z1) & np.all(lo <= hi, axis=1))
    z0 = np.where(empty, 1.0, z0)
    z1 = np.where(empty, 1.0, z1)
    safe_lo = np.where(empty[:, None], 0.0, lo)
    safe_hi = np.where(empty[:, None], 0.0, hi)
    u0, u1 = _axis_range(safe_lo[:, 0], safe_hi[:, 0], z0, z1, camera.fx, camera.cx,
                         camera.width)
    v0, v1 = _axis_range(safe_lo[:, 1], safe_hi[:, 1], z0, z1, camera.fy, camera.cy,
                         camera.height)
    win = np.stack([u0, u1, v0, v1], axis=1)
    empty |= (u0 >= u1) | (v0 >= v1)
    win[empty] = 0
    return np.ascontiguousarray(win)


def segment_windows(win: NDArray[np.int64], segment: NDArray[np.intp],
                    n_segments: int) -> NDArray[np.int64]:
    """Per segment, the bounding window of its shapes' windows (K, 4); ``segment``
    is sorted (shapes stored segment after segment)."""
    big = np.iinfo(np.int64).max
    empty = (win[:, 0] >= win[:, 1]) | (win[:, 2] >= win[:, 3])
    lo = np.where(empty[:, None], big, win[:, [0, 2]])
    hi = np.where(empty[:, None], -1, win[:, [1, 3]])
    starts = np.searchsorted(segment, np.arange(n_segments))
    has = np.bincount(segment, minlength=n_segments) > 0
    out = np.zeros((n_segments, 4), dtype=np.int64)
    if not has.any():
        return out
    mins = np.minimum.reduceat(lo, starts[has], axis=0)
    maxs = np.maximum.reduceat(hi, starts[has], axis=0)
    block = np.stack([mins[:, 0], maxs[:, 0], mins[:, 1], maxs[:, 1]], axis=1)
    block[(block[:, 0] >= block[:, 1]) | (block[:, 2] >= block[:, 3])] = 0
    out[has] = block
    return out
