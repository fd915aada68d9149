"""Bounding segments fitted to a URDF's link geometry (``hri robot shapes``).

A segment (a → b, radius r) stands for the flat-ended cylinder of radius r around
a → b: all three filter methods hold that cylinder (spheres (4.13)-(4.14),
cylinders (Algorithm II, longer with caps), ellipsoids (4.20)-(4.23) pass through
its rim), so a link whose geometry lies in its cylinders is removed by each.

Per link, in the link's own frame: the enclosing cylinder of the geometry's convex
hull vertices with the smallest *capsule* volume π r² (ℓ + 4r/3) (axis directions
tried: the link frame's axes and the hull's principal axes, then refined by a local
search; the cross-section is the smallest enclosing circle of the projected
vertices, so the geometry lies inside exactly). The capsule, not the cylinder's own
π r² ℓ, is what the spheres and ellipsoids of a segment grow to past its ends and
sides (each bulges by up to about r), so a short, wide cylinder, whose shapes reach
a radius beyond its flat ends, costs what it costs the filter: the fit prefers the
axis along the geometry's length. Where one cylinder is loose, the link is cut by
planes across the axis or a principal axis and each part gets its own cylinder, as
long as a cut lowers the capsule volume by ``min_gain``. The parts together hold
every surface point (each cylinder holds the convex hull of its part, re-measured
after the ends are rounded: :func:`finish`).
Coverage is measured on surface samples (seeded) and the volume ratio (cylinders'
union over the convex hull) by seeded Monte Carlo.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from hri_tools.robot.collision import Geometry, link_geometry, link_hulls, link_mesh
from hri_tools.robot.enclosing_circle import enclosing_circle
from hri_tools.robot.errors import RobotError

if TYPE_CHECKING:
    import trimesh

Array = NDArray[np.float64]

ROUND = 1e-6  # output resolution (m); radii and lengths are rounded outwards
_CUTS = (0.35, 0.5, 0.65)  # tried cut positions, as fractions of the axial extent
_STEPS = (0.2, 0.1, 0.05, 0.02, 0.01, 0.005)  # axis refinement steps (rad)


class Cylinder(NamedTuple):
    """A fitted segment in its link's frame: ends ``a``, ``b`` (m) and ``radius`` (m)."""

    a: Array
    b: Array
    radius: float

    @property
    def volume(self) -> float:
        """π r² ℓ (m³)."""
        return float(np.pi * self.radius**2 * np.linalg.norm(self.b - self.a))

    @property
    def cost(self) -> float:
        """What the fit minimises: the capsule volume π r² (ℓ + 4r/3) (m³), the flat
        cylinder plus a ball of its radius (see the module docstring)."""
        return float(np.pi * self.radius**2 * (np.linalg.norm(self.b - self.a)
                                               + 4.0 * self.radius / 3.0))


@dataclass(frozen=True)
class LinkFit:
    """The cylinders of one link and how well they fit its geometry.

    ``coverage``: share of ``samples`` surface points inside the cylinders;
    ``hull_volume``: the geometry's convex hull (m³); ``shapes_volume``: the union of
    the cylinders (m³, Monte Carlo); ``volume_ratio`` = shapes / hull.
    """

    link: str
    source: str
    kinds: tuple[str, ...]
    cylinders: tuple[Cylinder, ...]
    coverage: float
    samples: int
    hull_volume: float
    shapes_volume: float

    @property
    def volume_ratio(self) -> float | None:
        """Union of the cylinders over the convex hull of the geometry; None when the
        hull has no volume (flat geometry)."""
        return self.shapes_volume / self.hull_volume if self.hull_volume > 0 else None


@dataclass(frozen=True)
class RobotFit:
    """Fitted cylinders of every link with geometry, in URDF file order."""

    urdf: Path
    links: tuple[LinkFit, ...]
    padding: float
    seed: int
    skipped: tuple[str, ...] = field(default=())

    def segment_names(self, fit: LinkFit) -> tuple[str, ...]:
        """Segment names of a link: the link's name, or ``link_1``, ``link_2``, ..."""
        if len(fit.cylinders) == 1:
            return (fit.link,)
        return tuple(f"{fit.link}_{k + 1}" for k in range(len(fit.cylinders)))


# ----------------------------------------------------------------- one cylinder
def _basis(u: Array) -> tuple[Array, Array]:
    """Two unit vectors completing the unit ``u`` to a right-handed frame."""
    x, y, z = float(u[0]), float(u[1]), float(u[2])
    if abs(x) < 0.9:  # u × (1, 0, 0)
        e1 = np.array([0.0, z, -y]) / np.hypot(y, z)
    else:  # u × (0, 1, 0)
        e1 = np.array([-z, 0.0, x]) / np.hypot(x, z)
    a, b, c = e1
    return e1, np.array([y * c - z * b, z * a - x * c, x * b - y * a])


def cylinder_along(points: Array, u: Array) -> Cylinder:
    """The smallest cylinder with axis direction ``u`` holding ``points`` (N, 3)."""
    u = u / np.linalg.norm(u)
    e1, e2 = _basis(u)
    t = points @ u
    Q = points @ np.stack([e1, e2], axis=1)
    c2, r = enclosing_circle(Q)
    centre = c2[0] * e1 + c2[1] * e2
    return Cylinder(centre + t.min() * u, centre + t.max() * u, r)


def _rotate(u: Array, axis: Array, angle: float) -> Array:
    """``u`` turned by ``angle`` (rad) about the unit ``axis`` ⟂ ``u``."""
    v = u * np.cos(angle) + np.array([axis[1] * u[2] - axis[2] * u[1],
                                      axis[2] * u[0] - axis[0] * u[2],
                                      axis[0] * u[1] - axis[1] * u[0]]) * np.sin(angle)
    return v / np.linalg.norm(v)


def _candidates(points: Array) -> list[Array]:
    centred = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    return [*np.eye(3), *vt[: min(3, len(vt))]]


def fit_cylinder(points: Array, refine: bool = True) -> Cylinder:
    """Enclosing cylinder of ``points`` (N, 3) of least :attr:`Cylinder.cost` over the
    tried axes: the frame's axes and the principal axes, then (``refine``) a local
    search by rotations of shrinking angle."""
    best = min((cylinder_along(points, u) for u in _candidates(points)),
               key=lambda c: c.cost)
    if not refine:
        return best
    for step in _STEPS:
        improved = True
        while improved:
            improved = False
            u = _axis(best)
            e1, e2 = _basis(u)
            for axis in (e1, -e1, e2, -e2):
                trial = cylinder_along(points, _rotate(u, axis, step))
                if trial.cost < best.cost * (1 - 1e-9):
                    best, improved = trial, True
                    break
    return best


def _axis(c: Cylinder) -> Array:
    d = c.b - c.a
    n = np.linalg.norm(d)
    return d / n if n > 0 else np.array([0.0, 0.0, 1.0])


def _hull_points(vertices: Array) -> Array:
    from scipy.spatial import ConvexHull, QhullError

    try:
        return vertices[ConvexHull(vertices).vertices]
    except (QhullError, ValueError):  # flat or tiny geometry: keep every point
        return np.unique(vertices, axis=0)


# ----------------------------------------------------------------- parts of a link
def clip_triangles(tris: Array, normal: Array, origin: Array) -> Array:
    """The part of the triangles (F, 3, 3) where (p − origin)·normal ≥ 0, as triangles."""
    s = (tris - origin) @ normal
    inner = s >= 0
    count = inner.sum(axis=1)
    out = [tris[count == 3]]
    for n_in in (1, 2):
        m = count == n_in
        T, S, inn = tris[m], s[m], inner[m]
        k = np.argmax(inn if n_in == 1 else ~inn, axis=1)  # the odd vertex first
        order = (k[:, None] + np.arange(3)) % 3
        T = np.take_along_axis(T, order[:, :, None], axis=1)
        S = np.take_along_axis(S, order, axis=1)
        p01 = T[:, 0] + (S[:, 0] / (S[:, 0] - S[:, 1]))[:, None] * (T[:, 1] - T[:, 0])
        p02 = T[:, 0] + (S[:, 0] / (S[:, 0] - S[:, 2]))[:, None] * (T[:, 2] - T[:, 0])
        if n_in == 1:
            out.append(np.stack([T[:, 0], p01, p02], axis=1))
        else:
            out += [np.stack([p01, T[:, 1], T[:, 2]], axis=1),
                    np.stack([p01, T[:, 2], p02], axis=1)]
    return np.concatenate(out)


def _points(tris: Array) -> Array:
    return _hull_points(tris.reshape(-1, 3))


def _best_cut(tris: Array, cyl: Cylinder) -> tuple[float, list[tuple[Array, Cylinder]]] | None:
    """The cut across one of the tried directions that most lowers the cost
    (:attr:`Cylinder.cost`): (parts' cost, [(triangles, cylinder)] × 2), or None."""
    u = _axis(cyl)
    dirs = [u]
    for v in _candidates(_points(tris))[3:6]:  # the principal axes
        if abs(float(v @ u)) < 0.9:
            dirs.append(v)
    best = None
    for d in dirs:
        t = tris.reshape(-1, 3) @ d
        for f in _CUTS:
            origin = d * (t.min() + f * (t.max() - t.min()))
            parts = [clip_triangles(tris, -d, origin), clip_triangles(tris, d, origin)]
            if len(parts[0]) == 0 or len(parts[1]) == 0:
                continue
            fits = [fit_cylinder(_points(p), refine=False) for p in parts]
            vol = fits[0].cost + fits[1].cost
            if best is None or vol < best[0]:
                best = (vol, list(zip(parts, fits, strict=True)))
    return best


class Part(NamedTuple):
    """One fitted part of a link: its ``cylinder`` and the convex hull vertices
    ``points`` (N, 3) it holds (link frame, m)."""

    cylinder: Cylinder
    points: Array


def fit_link_cylinders(mesh: trimesh.Trimesh, *, max_parts: int = 3,
                       min_gain: float = 0.1) -> list[Part]:
    """Cylinders holding a mesh (link frame; the fit passes the elements' convex hulls):
    one, or up to ``max_parts`` where a cut lowers a part's cost (capsule volume) by at
    least the fraction ``min_gain``; each with the hull points of its part."""
    tris = np.asarray(mesh.triangles, dtype=float)
    parts = [(tris, fit_cylinder(_points(tris), refine=False))]
    while len(parts) < max_parts:
        options = [(i, _best_cut(m, c)) for i, (m, c) in enumerate(parts)]
        gains = [(parts[i][1].cost - cut[0], i, cut[1]) for i, cut in options
                 if cut is not None and cut[0] < (1 - min_gain) * parts[i][1].cost]
        if not gains:
            break
        _, i, split = max(gains, key=lambda g: g[0])
        parts[i:i + 1] = split
    out = [Part(fit_cylinder(pts), pts) for pts in (_points(m) for m, _ in parts)]
    main = (_axis(out[0].cylinder) if len(out) == 1
            else _axis(fit_cylinder(_points(tris), refine=False)))
    return sorted(out, key=lambda p: float((p.cylinder.a + p.cylinder.b) @ main))


def _round(x: Array) -> Array:
    return np.round(x, round(-np.log10(ROUND))) + 0.0


def finish(c: Cylinder, points: Array, padding: float, min_length: float = 1e-3) -> Cylinder:
    """``c`` grown by ``padding`` (m) all round, at least ``min_length`` long, with its
    ends rounded to :data:`ROUND` and its radius rounded up.

    Rounding the ends tilts the axis (by up to √3·ROUND/ℓ rad), so the result is
    re-measured against the rounded axis: every one of ``points`` (N, 3, the hull
    vertices ``c`` holds) lies at least ``padding`` inside the returned cylinder.
    """
    u = _axis(c)
    ell = float(np.linalg.norm(c.b - c.a))
    rho = float(np.max(np.linalg.norm(np.cross(points - c.a, u), axis=1)))
    lo = hi = padding + ROUND + max(0.0, (min_length - ell) / 2)
    for _ in range(20):
        length = ell + lo + hi
        tilt = 2.0 * np.sqrt(3.0) * ROUND / length  # bound on the rounded axis' turn
        a = _round(c.a - (lo + rho * tilt) * u)
        b = _round(c.b + (hi + rho * tilt) * u)
        d = b - a
        L = float(np.linalg.norm(d))
        w = d / L
        t = (points - a) @ w
        short_a = padding - float(t.min())  # > 0: a point nearer than padding to end a
        short_b = float(t.max()) + padding - L
        if short_a <= 0 and short_b <= 0:
            radial = float(np.max(np.linalg.norm(np.cross(points - a, w), axis=1)))
            r = float(np.ceil((radial + padding) / ROUND + 1.0)) * ROUND
            return Cylinder(a, b, round(r, round(-np.log10(ROUND))))
        lo += max(short_a, 0.0) + ROUND
        hi += max(short_b, 0.0) + ROUND
    raise RobotError("cylinder rounding did not converge")  # not reached: tilt is bounded


# ----------------------------------------------------------------- measures
def inside(points: Array,
           cylinders: tuple[Cylinder, ...] | list[Cylinder]) -> NDArray[np.bool_]:
    """Per point (N, 3), whether it lies in at least one cylinder (same frame)."""
    hit = np.zeros(len(points), dtype=bool)
    for c in cylinders:
        d = c.b - c.a
        dd = float(d @ d)
        t = (points - c.a) @ d / dd
        radial = points - c.a - t[:, None] * d
        r2 = np.einsum("ij,ij->i", radial, radial)
        hit |= (t >= -1e-12) & (t <= 1 + 1e-12) & (r2 <= c.radius**2 * (1 + 1e-12))
    return hit


def union_volume(cylinders: list[Cylinder], n: int, rng: np.random.Generator) -> float:
    """Volume (m³) of the cylinders' union by Monte Carlo with ``n`` points in its box."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for c in cylinders:
        u = _axis(c)
        ext = c.radius * np.sqrt(np.clip(1 - u * u, 0, 1))
        lo = np.minimum(lo, np.minimum(c.a, c.b) - ext)
        hi = np.maximum(hi, np.maximum(c.a, c.b) + ext)
    pts = lo + rng.random((n, 3)) * (hi - lo)
    return float(np.prod(hi - lo) * inside(pts, cylinders).mean())


def fit_link(link: str, geoms: list[Geometry], *, padding: float = 0.0, max_parts: int = 3,
             min_gain: float = 0.1, spacing: float = 0.004, seed: int = 0) -> LinkFit:
    """Fit one link's cylinders and measure coverage and volume ratio."""
    import trimesh
    from scipy.spatial import ConvexHull, QhullError

    mesh = link_mesh(geoms)
    cyls = tuple(finish(p.cylinder, p.points, padding) for p in
                 fit_link_cylinders(link_hulls(geoms), max_parts=max_parts, min_gain=min_gain))
    n = int(np.clip(np.ceil(mesh.area / spacing**2), 2000, 50000))
    samples, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
    coverage = float(inside(np.asarray(samples), cyls).mean())
    try:
        hull = float(ConvexHull(np.asarray(mesh.vertices)).volume)
    except (QhullError, ValueError):  # flat geometry
        hull = 0.0
    shapes = union_volume(list(cyls), 100_000, np.random.default_rng(seed))
    return LinkFit(link, geoms[0].source, tuple(sorted({g.kind for g in geoms})), cyls,
                   coverage, n, hull, shapes)


def fit_robot(urdf: str | Path, *, padding: float = 0.0, max_parts: int = 3,
              min_gain: float = 0.1, spacing: float = 0.004, seed: int = 0,
              progress: Callable[[int, int, str], None] | None = None) -> RobotFit:
    """Cylinders for every link of ``urdf`` with geometry, in the link frames.

    ``padding`` (m) grows every cylinder all round; ``max_parts`` cylinders at most
    per link; ``min_gain``: the least capsule-volume fraction a cut must save; ``spacing``
    (m): about one coverage sample per spacing² of surface; ``seed``: the sampling
    seed; ``progress(done, total, link)`` is called before each link.
    """
    from hri_tools.robot.urdf import load_urdf

    if padding < 0 or not np.isfinite(padding):
        raise RobotError(f"padding {padding!r} m must be ≥ 0")
    if max_parts < 1:
        raise RobotError(f"max_parts {max_parts!r} must be ≥ 1")
    path = Path(urdf)
    desc = load_urdf(path)
    geometry = link_geometry(path)
    fits = []
    todo = [ln for ln in desc.links if ln in geometry]
    for k, link in enumerate(todo):
        if progress is not None:
            progress(k, len(todo), link)
        fits.append(fit_link(link, geometry[link], padding=padding, max_parts=max_parts,
                             min_gain=min_gain, spacing=spacing, seed=seed))
    skipped = tuple(ln for ln in desc.links if ln not in geometry)
    return RobotFit(path, tuple(fits), float(padding), int(seed), skipped)
