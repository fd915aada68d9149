"""Method of cylinders, Algorithm II following Observation 1, eqs. (4.15)-(4.18).

One cylinder per segment J_i → J_i+1 of radius r_i. For a point p_o,
λ = −(p_Ji − p_o)·(p_Ji+1 − p_Ji)/‖p_Ji+1 − p_Ji‖² (4.16) locates the nearest point of
the axis line (4.15); the distance to the axis is
r_o,min = ‖(p_o − p_Ji) × (p_o − p_Ji+1)‖/‖p_Ji+1 − p_Ji‖ (4.18). The point is on link
i when 0 < λ < 1 (Observation 1) and r_o,min < r_i. [resolved] Algorithm II as
printed also deletes every point with λ outside (0, 1); we follow Observation 1.
The test is evaluated squared: ‖(p_o − p_Ji) × (p_o − p_Ji+1)‖² < r_i² ‖p_Ji+1 − p_Ji‖².
A zero-length segment contains no point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hri_tools.filtering.segments import LinkSegments

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Cylinders:
    """One cylinder per segment (S = K): axis from p1 to p2, radius r."""

    p1: Array  # (S, 3)
    p2: Array  # (S, 3)
    radii: Array  # (S,)
    segment: NDArray[np.intp]
    seg_ends: Array
    codes: NDArray[np.uint16]
    lam: int = 1
    method: str = "cylinders"

    @property
    def axis(self) -> Array:
        """p_Ji+1 − p_Ji per cylinder."""
        return self.p2 - self.p1

    @property
    def dd(self) -> Array:
        """‖p_Ji+1 − p_Ji‖² per cylinder."""
        d = self.axis
        return d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]

    @property
    def r2dd(self) -> Array:
        """r_i² ‖p_Ji+1 − p_Ji‖², the bound of the squared cross product."""
        return (self.radii * self.radii) * self.dd

    @property
    def n_shapes(self) -> int:
        """Number of cylinders."""
        return int(self.p1.shape[0])

    @property
    def per_segment(self) -> int:
        """Cylinders per segment (1)."""
        return 1

    def contains(self, points: Array, s: int) -> NDArray[np.bool_]:
        """0 < λ < 1 (4.16, Observation 1) and r_o,min < r_i (4.18), per point (N, 3)."""
        x1, y1, z1 = self.p1[s]
        x2, y2, z2 = self.p2[s]
        dx, dy, dz = x2 - x1, y2 - y1, z2 - z1
        dd = self.dd[s]
        if not dd > 0.0:
            return np.zeros(points.shape[0], dtype=bool)
        ax = points[:, 0] - x1
        ay = points[:, 1] - y1
        az = points[:, 2] - z1
        bx = points[:, 0] - x2
        by = points[:, 1] - y2
        bz = points[:, 2] - z2
        lam = (ax * dx + ay * dy + az * dz) / dd
        cx = ay * bz - az * by
        cy = az * bx - ax * bz
        cz = ax * by - ay * bx
        return (lam > 0.0) & (lam < 1.0) & (cx * cx + cy * cy + cz * cz < self.r2dd[s])

    def enlarged(self, margin: float) -> Cylinders:
        """Grown by ``margin`` in every direction: radius r + margin and each end moved
        out by margin along the axis (§4.3.3)."""
        d = self.axis
        n = np.linalg.norm(d, axis=1)
        u = np.divide(d, n[:, None], out=np.zeros_like(d), where=n[:, None] > 0)
        return Cylinders(self.p1 - margin * u, self.p2 + margin * u, self.radii + margin,
                         self.segment, self.seg_ends, self.codes, self.lam)

    def aabb(self, T: Array) -> tuple[Array, Array]:
        """Exact axis-aligned boxes of the cylinders in frame T; empty (lo > hi) for a
        zero-length one."""
        R, t = T[:3, :3], T[:3, 3]
        q1 = self.p1 @ R.T + t
        q2 = self.p2 @ R.T + t
        d = q2 - q1
        n = np.linalg.norm(d, axis=1)
        u = np.divide(d, n[:, None], out=np.zeros_like(d), where=n[:, None] > 0)
        ext = self.radii[:, None] * np.sqrt(np.clip(1.0 - u * u, 0.0, 1.0))
        lo = np.minimum(q1, q2) - ext
        hi = np.maximum(q1, q2) + ext
        empty = ~(n > 0)
        lo[empty] = np.inf
        hi[empty] = -np.inf
        return lo, hi

    def extent(self) -> Array:
        """Per segment, the farthest a shape reaches from the segment: r_i, or
        sqrt(e² + r_i²) when the cylinder runs e past the segment's ends (caps)."""
        beyond = np.maximum(np.linalg.norm(self.p1 - self.seg_ends[:, 0], axis=1),
                            np.linalg.norm(self.p2 - self.seg_ends[:, 1], axis=1))
        return np.sqrt(beyond**2 + self.radii**2)


def build_cylinders(segs: LinkSegments, lam: int = 5, caps: bool = False) -> Cylinders:
    """One cylinder per segment, Algorithm II (``lam`` is not used: λ is (4.16)).

    ``caps=True`` (ours, not the dissertation's) lengthens each cylinder by its radius
    at both ends, so that the joints, which Observation 1 leaves out of both
    neighbouring links, are covered as well. A fitted segment (``segs.fitted``: its
    cylinder already holds the link's geometry, joint housings included) gets no caps;
    its padding (``segs.padding``) lengthens it at both ends instead, so that a padded
    fitted cylinder is grown all round, as ``hri robot shapes --padding`` grows it.
    """
    del lam
    n = len(segs)
    cyl = Cylinders(np.ascontiguousarray(segs.ends[:, 0]), np.ascontiguousarray(segs.ends[:, 1]),
                    segs.radii.copy(), np.arange(n), segs.ends, segs.codes)
    grow = np.where(segs.fitted, segs.padding, segs.radii if caps else 0.0)
    if not np.any(grow):
        return cyl
    d = cyl.axis
    ell = np.linalg.norm(d, axis=1)
    u = np.divide(d, ell[:, None], out=np.zeros_like(d), where=ell[:, None] > 0)
    ext = grow[:, None] * u
    return Cylinders(cyl.p1 - ext, cyl.p2 + ext, cyl.radii, cyl.segment, cyl.seg_ends,
                     cyl.codes)
