"""Pinhole camera model (4.1), (4.5), (4.12): intrinsics, projection, back-projection.

Optical frame per REP 103: z forward, x right, y down. Pixel (u, v) = (column,
row); the centre of pixel (0, 0) is at (0, 0). A camera with lens distortion is a
:class:`~hri_tools.geometry.distortion.DistortedCamera` (a subclass carrying the
per-pixel ray table); code that needs the rays checks :attr:`PinholeCamera.distorted`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics f s_x, f s_y, c_x, c_y (px) of a distortion-free camera, (4.1)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def distorted(self) -> bool:
        """False: the pixels are those of a pinhole (the rays are separable per column
        and row)."""
        return False

    @property
    def rays(self) -> Array:
        """(H, W, 2) normalized coordinates (x/z, y/z) of each pixel centre:
        ((u − c_x)/(f s_x), (v − c_y)/(f s_y))."""
        v, u = np.mgrid[0:self.height, 0:self.width].astype(float)
        return np.stack([(u - self.cx) / self.fx, (v - self.cy) / self.fy], -1)

    @property
    def K(self) -> Array:
        """3×3 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, width: int, height: int) -> PinholeCamera:
        """The same lens at another resolution (intrinsics scaled per axis)."""
        sx, sy = width / self.width, height / self.height
        return PinholeCamera(width, height, self.fx * sx, self.fy * sy, self.cx * sx, self.cy * sy)

    def project(self, points: ArrayLike) -> Array:
        """Camera-frame points (N, 3) to pixels (N, 2): u = f s_x x/z + c_x, v = f s_y y/z + c_y."""
        P = np.asarray(points, dtype=float)
        z = P[..., 2]
        return np.stack([self.fx * P[..., 0] / z + self.cx, self.fy * P[..., 1] / z + self.cy], -1)

    def back_project(self, u: ArrayLike, v: ArrayLike, z: ArrayLike) -> Array:
        """Pixels with depth to camera-frame points, (4.5) and (4.12):
        x = (u − c_x) z / (f s_x), y = (v − c_y) z / (f s_y)."""
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        z = np.asarray(z, dtype=float)
        return np.stack([(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z], -1)
