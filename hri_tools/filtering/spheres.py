"""Method of spheres, Algorithm I, eqs. (4.13)-(4.14).

Each segment J_i → J_i+1 (length ℓ, radius r_i) is split by d = ℓ/λ into λ parts; the
n_p = ℓ/d + 1 = λ + 1 points p_Ji + (k/λ)(p_Ji+1 − p_Ji), k = 0..λ (4.13), are the
centres of spheres of radius r_s = sqrt((d/2)² + r_i²) (4.14). A point p_o is robot
when ‖p_o − δ‖ < r_s for some centre δ.

A fitted segment (ends on the link's geometry, not on joints; ours, not the
dissertation's) gets (4.13)-(4.14) on the segment shortened by ℓ/(2(λ + 1)) at each end
(:func:`sphere_ends`): the λ + 1 slabs of width d = ℓ/(λ + 1) around the centres then
tile the segment's cylinder exactly, instead of running d/2 past each end with the
end spheres centred on the ends.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hri_tools.filtering.segments import LinkSegments, segment_lengths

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
    """r_s = sqrt((d/2)² + r_i²) with d = ℓ/λ, eq. (4.14), per segment."""
    ell = np.array(length, dtype=float)  # a C-contiguous copy, of any shape
    out = np.empty_like(ell)
    _radii(ell.reshape(-1), np.broadcast_to(np.asarray(radius, dtype=float), ell.shape)
           .reshape(-1).copy(), int(lam), out.reshape(-1))
    return out


@njit(cache=True)
def _radii(length: Array, radius: Array, lam: int, out: Array) -> None:
    """(4.14) into ``out``, per segment."""
    for i in range(length.shape[0]):
        d = length[i] / lam
        h = d / 2.0
        out[i] = np.sqrt(h * h + radius[i] * radius[i])


@njit(cache=True)
def _spheres(ends: Array, radius: Array, lam: int, centres: Array, radii: Array) -> None:
    """Algorithm I for every segment: the λ + 1 centres (4.13) p_Ji + (k/λ)(p_Ji+1 − p_Ji)
    and the radius (4.14) (rows of ``centres``, ``radii``)."""
    n = lam + 1
    length = np.empty(ends.shape[0])
    segment_lengths(ends, length)
    r_s = np.empty(ends.shape[0])
    _radii(length, radius, lam, r_s)
    for s in range(ends.shape[0]):
        for k in range(n):
            f = k / lam
            for i in range(3):
                centres[s * n + k, i] = ends[s, 0, i] + f * (ends[s, 1, i] - ends[s, 0, i])
            radii[s * n + k] = r_s[s]


def sphere_ends(ends: Array, fitted: NDArray[np.bool_], lam: int) -> Array:
    """The segments whose (4.13) points are the sphere centres, from ``ends`` (K, 2, 3;
    m, any one frame), ``fitted`` (K) and λ = ``lam``: each fitted one shortened by
    ℓ/(2(λ + 1)) at both ends (its λ + 1 slabs of ℓ/(λ + 1) tile it), the others as
    they are (a copy)."""
    out = np.array(ends, dtype=float)
    step = (out[:, 1] - out[:, 0]) / (2.0 * (lam + 1))
    out[fitted, 0] += step[fitted]
    out[fitted, 1] -= step[fitted]
    return out


def build_spheres(segs: LinkSegments, lam: int = 5) -> Spheres:
    """Spheres of every segment, Algorithm I: centres (4.13) and radii (4.14), fitted
    segments first shortened (:func:`sphere_ends`)."""
    n = len(segs)
    ends = np.ascontiguousarray(sphere_ends(segs.ends, segs.fitted, lam))
    centres = np.empty((n * (lam + 1), 3))
    radii = np.empty(n * (lam + 1))
    _spheres(ends, np.ascontiguousarray(segs.radii, dtype=float), int(lam), centres, radii)
    return Spheres(centres, radii, np.repeat(np.arange(n), lam + 1), segs.ends, segs.codes, lam)
