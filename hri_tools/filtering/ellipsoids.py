"""Method of ellipsoids, Algorithm III, eqs. (4.19)-(4.24), as resolved in the spec.

With d = ℓ/λ, semi-axes a = (r_i + sqrt(r_i² + d²))/2 along the link and
b = c = sqrt((r_i² + r_i sqrt(r_i² + d²))/2) across it ((4.20)-(4.23)), the corner
(d/2, r_i) of a cylinder section of length d lies on the ellipse. [resolved] λ
ellipsoids per link, each centred on the midpoint of one of the λ sub-segments,
major axis along the link. A point is inside when x²/a² + (y² + z²)/b² < 1 (4.19) in
the ellipsoid's frame, p_i = R_bi^T (p_o − p_bi) (4.24).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from hri_tools.filtering.segments import LinkSegments

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Ellipsoids:
    """λ spheroids per segment (S = K λ): centre, frame R (columns: link axis, two
    normals), semi-axes a (along) and b = c (across)."""

    centres: Array  # (S, 3)
    frames: Array  # (S, 3, 3)
    a: Array  # (S,)
    b: Array  # (S,)
    segment: NDArray[np.intp]
    seg_ends: Array
    codes: NDArray[np.uint16]
    lam: int
    method: str = "ellipsoids"

    @property
    def ia2(self) -> Array:
        """1/a² per ellipsoid."""
        return 1.0 / (self.a * self.a)

    @property
    def ib2(self) -> Array:
        """1/b² per ellipsoid."""
        return 1.0 / (self.b * self.b)

    @property
    def n_shapes(self) -> int:
        """Number of ellipsoids."""
        return int(self.centres.shape[0])

    @property
    def per_segment(self) -> int:
        """Ellipsoids per segment, λ."""
        return self.lam

    def contains(self, points: Array, s: int) -> NDArray[np.bool_]:
        """(4.24) then x²/a² + (y² + z²)/b² < 1 (4.19), per point (N, 3)."""
        c = self.centres[s]
        R = self.frames[s]
        dx = points[:, 0] - c[0]
        dy = points[:, 1] - c[1]
        dz = points[:, 2] - c[2]
        x = dx * R[0, 0] + dy * R[1, 0] + dz * R[2, 0]
        y = dx * R[0, 1] + dy * R[1, 1] + dz * R[2, 1]
        z = dx * R[0, 2] + dy * R[1, 2] + dz * R[2, 2]
        return x * x * self.ia2[s] + (y * y + z * z) * self.ib2[s] < 1.0

    def enlarged(self, margin: float) -> Ellipsoids:
        """Semi-axes a + margin, b + margin (contains every point within ``margin`` of
        the ellipsoid, §4.3.3)."""
        return replace(self, a=self.a + margin, b=self.b + margin)

    def aabb(self, T: Array) -> tuple[Array, Array]:
        """Exact axis-aligned boxes of the spheroids in frame T."""
        R, t = T[:3, :3], T[:3, 3]
        c = self.centres @ R.T + t
        u = self.frames[:, :, 0] @ R.T
        ext = np.sqrt((self.a**2)[:, None] * u * u
                      + (self.b**2)[:, None] * np.clip(1.0 - u * u, 0.0, 1.0))
        return c - ext, c + ext

    def extent(self) -> Array:
        """Per segment, the farthest a shape reaches from the segment: a (≥ b)."""
        return np.maximum(self.a, self.b).reshape(-1, self.per_segment).max(axis=1)


def semi_axes(length: Array, radius: Array, lam: int) -> tuple[Array, Array]:
    """a = (r_i + sqrt(r_i² + d²))/2 and b = sqrt((r_i² + r_i sqrt(r_i² + d²))/2),
    d = ℓ/λ, eqs. (4.20)-(4.23)."""
    d = length / lam
    s = np.sqrt(radius**2 + d**2)
    return (radius + s) / 2.0, np.sqrt((radius**2 + radius * s) / 2.0)


def link_frames(ends: Array) -> Array:
    """Rotation per segment (K, 3, 3) whose first column is the link direction."""
    d = ends[:, 1] - ends[:, 0]
    n = np.linalg.norm(d, axis=1)
    x = np.where(n[:, None] > 0, d / np.where(n > 0, n, 1.0)[:, None], [1.0, 0.0, 0.0])
    helper = np.eye(3)[np.argmin(np.abs(x), axis=1)]
    y = np.cross(x, helper)
    y /= np.linalg.norm(y, axis=1)[:, None]
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=2)


def build_ellipsoids(segs: LinkSegments, lam: int = 5) -> Ellipsoids:
    """λ ellipsoids per segment, centred on the sub-segment midpoints."""
    p1 = segs.ends[:, 0]
    p2 = segs.ends[:, 1]
    a, b = semi_axes(segs.lengths, segs.radii, lam)
    k = (np.arange(lam) + 0.5) / lam
    centres = p1[:, None, :] + k[None, :, None] * (p2 - p1)[:, None, :]
    frames = np.repeat(link_frames(segs.ends), lam, axis=0)
    n = len(segs)
    return Ellipsoids(np.ascontiguousarray(centres.reshape(-1, 3)), np.ascontiguousarray(frames),
                      np.repeat(a, lam), np.repeat(b, lam), np.repeat(np.arange(n), lam),
                      segs.ends, segs.codes, lam)
