"""Do the bounding shapes cover the robot's real geometry? Padding needed per link.

Points are sampled on every link's geometry of the URDF (collision primitives and
meshes, the visual geometry where a link has no collision; housings, flanges, tools
included; :mod:`hri_tools.filtering.urdf_geometry`) and placed with forward
kinematics. For each point and each method
we compute the smallest radius r' of each segment whose shapes would contain it
(spheres: ‖x − δ‖² < (d/2)² + r'² (4.14); cylinders: r_o,min < r' with 0 < λ < 1
(4.16)-(4.18), impossible past the ends; ellipsoids: (4.19) with a(r'), b(r') of
(4.20)-(4.23), in closed form), and from it the padding needed:

- ``needed_any``: the global padding at which some segment covers every point of
  the link, over the given configurations;
- ``needed_own``: the padding the link's own segment(s) alone need (the segments
  rigid with the link; what ``padding_per_link`` would need), independent of q.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.filtering.pipeline import RobotFilter
from hri_tools.filtering.segments import LinkSegments, padded_segments
from hri_tools.filtering.shapes import check_method
from hri_tools.filtering.spheres import sphere_ends
from hri_tools.filtering.urdf_geometry import collision_geometry, sample_links
from hri_tools.geometry.transforms import transform_points
from hri_tools.robot import RobotModel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class LinkCoverage:
    """Coverage of one URDF link's collision geometry by one method."""

    link: str
    method: str
    samples: int
    needed_any: float  # m of global padding (≤ 0: covered with room to spare; inf: cannot)
    needed_own: float  # m of padding on the link's own segments alone (inf: cannot)
    covered: float  # share of samples covered at the filter's padding, over all q
    coverable: float  # share of samples that some padding covers
    needed_coverable: float  # m of global padding that covers all coverable samples
    worst_segment: str  # segment nearest to covering the worst coverable point


def _sphere_r(x: Array, p1: Array, p2: Array, lam: int) -> Array:
    d2 = float(np.sum((p2 - p1) ** 2)) / lam**2
    best = np.full(len(x), np.inf)
    for k in range(lam + 1):
        c = p1 + (k / lam) * (p2 - p1)
        best = np.minimum(best, np.sum((x - c) ** 2, axis=1))
    return np.sqrt(np.maximum(best - d2 / 4.0, 0.0))


def _cylinder_r(x: Array, p1: Array, p2: Array, caps: bool = False) -> Array:
    d = p2 - p1
    dd = float(d @ d)
    if dd == 0.0:
        return np.full(len(x), np.inf)
    lam = ((x - p1) @ d) / dd
    rho = np.linalg.norm(np.cross(x - p1, x - p2), axis=1) / np.sqrt(dd)
    if caps:  # the cylinder runs r' past each end: need r' > −t and r' > t − ℓ too
        ell = np.sqrt(dd)
        t = lam * ell
        return np.maximum(rho, np.maximum(-t, t - ell))
    return np.where((lam > 0) & (lam < 1), rho, np.inf)


def _ellipsoid_r(x: Array, p1: Array, p2: Array, lam: int) -> Array:
    """Closed form: with D = d²/4, (4.20)-(4.23) give b² = a² − D and r = a − D/a, so
    X²/A + ρ²/(A − D) = 1 is a quadratic in A = a² (X along the link, ρ across)."""
    d = p2 - p1
    ell = float(np.linalg.norm(d))
    u = d / ell if ell > 0 else np.array([1.0, 0.0, 0.0])
    D = (ell / lam) ** 2 / 4.0
    best = np.full(len(x), np.inf)
    for k in range(lam):
        v = x - (p1 + ((k + 0.5) / lam) * d)
        X2 = (v @ u) ** 2
        rho2 = np.maximum(np.sum(v * v, axis=1) - X2, 0.0)
        B = D + X2 + rho2
        A = 0.5 * (B + np.sqrt(np.maximum(B * B - 4.0 * X2 * D, 0.0)))
        a = np.sqrt(A)
        r = np.where(a > 0, a - np.divide(D, a, out=np.zeros_like(a), where=a > 0), 0.0)
        best = np.minimum(best, np.maximum(r, 0.0))
    return best


def _grown_cylinder_padding(x: Array, p1: Array, p2: Array, r: float) -> Array:
    """Per point, the padding p at which the cylinder p1 → p2 of radius r, grown by p
    all round (a fitted segment's), holds it: max(ρ − r, −t, t − ℓ)."""
    d = p2 - p1
    ell = float(np.linalg.norm(d))
    if ell == 0.0:
        return np.full(len(x), np.inf)
    t = (x - p1) @ (d / ell)
    rho = np.linalg.norm(np.cross(x - p1, x - p2), axis=1) / ell
    return np.maximum(rho - r, np.maximum(-t, t - ell))


def needed_radius(method: str, x: Array, p1: Array, p2: Array, lam: int = 5,
                  cylinder_caps: bool = False) -> Array:
    """Per point, the smallest link radius r' at which the segment's shapes contain it."""
    check_method(method)
    if method == "spheres":
        return _sphere_r(x, p1, p2, lam)
    if method == "cylinders":
        return _cylinder_r(x, p1, p2, cylinder_caps)
    return _ellipsoid_r(x, p1, p2, lam)


def needed_padding(method: str, segs: LinkSegments, x: Array, lam: int = 5,
                   cylinder_caps: bool = False) -> tuple[Array, NDArray[np.intp]]:
    """Per point, min over segments of (needed radius − radius), and the segment (a
    fitted segment's spheres are centred inside it, and its cylinder has no caps and
    grows all round with the padding, as the filter builds them)."""
    ends = sphere_ends(segs.ends, segs.fitted, lam) if method == "spheres" else segs.ends
    need = np.stack([_grown_cylinder_padding(x, p1, p2, r)
                     if fit and method == "cylinders"
                     else needed_radius(method, x, p1, p2, lam, cylinder_caps and not fit) - r
                     for (p1, p2), r, fit in zip(ends, segs.radii, segs.fitted, strict=True)])
    k = np.argmin(need, axis=0)
    return need[k, np.arange(len(x))], k


def rigid_body(model: RobotModel) -> dict[str, str]:
    """Each link's body: the nearest ancestor (or itself) reached over a movable joint."""
    parent = {j.child: j for j in model.description.joints}
    out = {}
    for link in model.links:
        b = link
        while b in parent and not parent[b].movable:
            b = parent[b].parent
        out[link] = b
    return out


def coverage(filt: RobotFilter, qs: Iterable[ArrayLike], method: str | None = None,
             spacing: float = 0.01, seed: int = 0) -> list[LinkCoverage]:
    """Per URDF link with geometry, how well a filter's method (or
    ``method``) covers it at configurations ``qs``; padding is reported relative to
    the filter's radii without its global padding (per-link padding included)."""
    method = check_method(method or filt.method)
    model, lam = filt.model, filt.lam
    caps = filt.cylinder_caps
    samples = sample_links(collision_geometry(model.description.source), spacing, seed)
    qs = [np.asarray(q, dtype=float) for q in qs]
    body = rigid_body(model)

    def segs_at(q: NDArray) -> LinkSegments:
        return padded_segments(model, q, 0.0, filt.padding_per_link, filt.table)

    q0 = np.zeros(model.n)
    segs0 = segs_at(q0)
    seg_body = [body[ln] for ln in segs0.links]
    worst = {ln: -np.inf for ln in samples}
    worst_fin = {ln: -np.inf for ln in samples}
    worst_seg = dict.fromkeys(samples, "")
    covered = dict.fromkeys(samples, 0)
    finite = dict.fromkeys(samples, 0)
    for q in qs:
        poses = model.link_poses(q)
        segs = segs_at(q)
        for ln, local in samples.items():
            x = transform_points(poses[ln], local)
            need, k = needed_padding(method, segs, x, lam, caps)
            worst[ln] = max(worst[ln], float(need.max()))
            fin = np.isfinite(need)
            finite[ln] += int(fin.sum())
            if fin.any():
                i = int(np.flatnonzero(fin)[np.argmax(need[fin])])
                if need[i] > worst_fin[ln]:
                    worst_fin[ln] = float(need[i])
                    worst_seg[ln] = segs.names[int(k[i])]
            covered[ln] += int((need < filt.padding).sum())
    out = []
    poses0 = model.link_poses(q0)
    for ln, local in samples.items():
        own = [i for i, b in enumerate(seg_body) if b == body[ln]]
        if own:
            x = transform_points(poses0[ln], local)
            sub = LinkSegments(tuple(segs0.names[i] for i in own),
                               tuple(segs0.links[i] for i in own), segs0.codes[own],
                               segs0.ends[own], segs0.radii[own], segs0.fitted[own])
            need_own = float(np.max(needed_padding(method, sub, x, lam, caps)[0]))
        else:
            need_own = float("inf")
        n = len(local) * max(len(qs), 1)
        out.append(LinkCoverage(ln, method, len(local), worst[ln], need_own, covered[ln] / n,
                                finite[ln] / n, worst_fin[ln], worst_seg[ln]))
    return out
