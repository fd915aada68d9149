"""Method of spheres, Algorithm I, eqs. (4.13)-(4.14).

Each segment J_i → J_i+1 (length ℓ, radius r_i) is split by d = ℓ/λ into λ parts; the
n_p = ℓ/d + 1 = λ + 1 points p_Ji + (k/λ)(p_Ji+1 − p_Ji), k = 0..λ (4.13), are the
centres of spheres of radius r_s = sqrt((d/2)² + r_i²) (4.14). A point p_o is robot
when ‖p_o − δ‖ < r_s for some centre δ.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from hri_tools.filtering.segments import LinkSegments

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Spheres:
    """λ + 1 spheres per segment, stored segment after segment (S = K (λ + 1))."""

    centres: Array  # (S, 3)
    radii: Array  # (S,)
    segment: NDArray[np.intp]  # (S,) segment index of each sphere
    seg_ends: Array  # (K, 2, 3)
    codes: NDArray[np.uint16]  # (K,) label code per segment
    lam: int
    method: str = "spheres"

    @property
    def r2(self) -> Array:
        """r_s² per sphere (the compared quantity)."""
        return self.radii * self.radii

    @property
    def n_shapes(self) -> int:
        """Number of spheres S."""
        return int(self.centres.shape[0])

    @property
    def per_segment(self) -> int:
        """Spheres per segment, λ + 1."""
        return self.lam + 1

    def contains(self, points: Array, s: int) -> NDArray[np.bool_]:
        """‖p_o − δ_s‖² < r_s² for each point (N, 3), Algorithm I's test."""
        c = self.centres[s]
        dx = points[:, 0] - c[0]
        dy = points[:, 1] - c[1]
        dz = points[:, 2] - c[2]
        return dx * dx + dy * dy + dz * dz < self.r2[s]

    def enlarged(self, margin: float) -> Spheres:
        """The same spheres with radii r_s + margin (§4.3.3)."""
        return replace(self, radii=self.radii + margin)

    def aabb(self, T: Array) -> tuple[Array, Array]:
        """Axis-aligned boxes (lo, hi), (S, 3) each, of the spheres seen in frame T."""
        c = self.centres @ T[:3, :3].T + T[:3, 3]
        r = self.radii[:, None]
        return c - r, c + r

    def extent(self) -> Array:
        """Per segment, the farthest a shape reaches from the segment: r_s."""
        return self.radii.reshape(-1, self.per_segment).max(axis=1)


def sphere_radius(length: Array, radius: Array, lam: int) -> Array:
    """r_s = sqrt((d/2)² + r_i²) with d = ℓ/λ, eq. (4.14)."""
    d = length / lam
    return np.sqrt((d / 2.0) ** 2 + radius**2)


def build_spheres(segs: LinkSegments, lam: int = 5) -> Spheres:
    """Spheres of every segment, Algorithm I: centres (4.13) and radii (4.14)."""
    p1 = segs.ends[:, 0]
    p2 = segs.ends[:, 1]
    r_s = sphere_radius(segs.lengths, segs.radii, lam)
    k = np.arange(lam + 1) / lam
    centres = p1[:, None, :] + k[None, :, None] * (p2 - p1)[:, None, :]
    n = len(segs)
    return Spheres(np.ascontiguousarray(centres.reshape(-1, 3)),
                   np.repeat(r_s, lam + 1), np.repeat(np.arange(n), lam + 1),
                   segs.ends, segs.codes, lam)
