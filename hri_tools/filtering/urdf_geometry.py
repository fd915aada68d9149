"""Points sampled on a URDF's link geometry (primitives and meshes).

Used to check whether the bounding shapes cover the robot's real geometry (the
stand-in has motor housings, flanges and tool boxes that stick out of the link
radii; a Panda's links are meshes). The geometry is read by the robot package's one
URDF geometry reader (:func:`hri_tools.robot.collision.link_geometry`: collision
elements, the visual ones where a link has none; box, cylinder, sphere, capsule,
mesh). Primitives are sampled on their exact surface, meshes on their triangles
(trimesh, area-weighted).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hri_tools.geometry.transforms import transform_points
from hri_tools.robot.collision import Geometry, geometry_mesh, link_geometry

Array = NDArray[np.float64]


def collision_geometry(urdf: str | Path) -> list[Geometry]:
    """Every link's geometry elements of a URDF, links in file order."""
    return [g for geoms in link_geometry(urdf).values() for g in geoms]


def area(g: Geometry) -> float:
    """Surface area of one element (m²; a mesh: its triangles' sum, scale applied)."""
    if g.kind == "box":
        x, y, z = g.size
        return 2.0 * (x * y + y * z + x * z)
    if g.kind == "cylinder":
        r, h = g.size
        return 2.0 * np.pi * r * (r + h)
    if g.kind == "capsule":
        r, h = g.size
        return 2.0 * np.pi * r * h + 4.0 * np.pi * r * r
    if g.kind == "sphere":
        (r,) = g.size
        return 4.0 * np.pi * r * r
    return float(geometry_mesh(g).area)


def _box(size: tuple[float, ...], n: int, rng: np.random.Generator) -> Array:
    x, y, z = size
    areas = np.array([y * z, y * z, x * z, x * z, x * y, x * y])
    face = rng.choice(6, size=n, p=areas / areas.sum())
    p = (rng.random((n, 3)) - 0.5) * np.array(size)
    axis = face // 2
    sign = np.where(face % 2 == 0, 0.5, -0.5)
    p[np.arange(n), axis] = sign * np.array(size)[axis]
    return p


def _cylinder(size: tuple[float, ...], n: int, rng: np.random.Generator) -> Array:
    r, h = size
    side = 2 * np.pi * r * h
    cap = np.pi * r * r
    part = rng.choice(3, size=n, p=np.array([side, cap, cap]) / (side + 2 * cap))
    phi = rng.random(n) * 2 * np.pi
    rho = np.where(part == 0, r, r * np.sqrt(rng.random(n)))
    z = np.where(part == 0, (rng.random(n) - 0.5) * h, np.where(part == 1, h / 2, -h / 2))
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def _sphere(size: tuple[float, ...], n: int, rng: np.random.Generator) -> Array:
    v = rng.standard_normal((n, 3))
    return size[0] * v / np.linalg.norm(v, axis=1)[:, None]


def _capsule(size: tuple[float, ...], n: int, rng: np.random.Generator) -> Array:
    """Side of the cylinder (radius r, length h along z) and its two hemispherical caps."""
    r, h = size
    side = 2 * np.pi * r * h
    on_side = rng.random(n) < side / (side + 4 * np.pi * r * r)
    phi = rng.random(n) * 2 * np.pi
    tube = np.stack([r * np.cos(phi), r * np.sin(phi), (rng.random(n) - 0.5) * h], axis=1)
    ball = _sphere((r,), n, rng)
    ball[:, 2] += np.sign(ball[:, 2]) * h / 2
    return np.where(on_side[:, None], tube, ball)


_PRIMITIVES = {"box": _box, "cylinder": _cylinder, "sphere": _sphere, "capsule": _capsule}


def sample_surface(g: Geometry, n: int, rng: np.random.Generator) -> Array:
    """``n`` points uniformly on the element's surface, in its link's frame (a mesh:
    area-weighted on its triangles, seeded from ``rng``)."""
    if g.kind == "mesh":
        import trimesh

        pts, _ = trimesh.sample.sample_surface(geometry_mesh(g), n,
                                               seed=int(rng.integers(2**31)))
        return np.asarray(pts, dtype=float)
    return transform_points(g.origin, _PRIMITIVES[g.kind](g.size, n, rng))


def sample_links(geoms: list[Geometry], spacing: float = 0.01,
                 seed: int = 0) -> dict[str, Array]:
    """Surface points of every link (link frame), about one per spacing² (m²) of area,
    at least 16 per element; ``seed`` fixes the draw."""
    rng = np.random.default_rng(seed)
    out: dict[str, list[Array]] = {}
    for g in geoms:
        n = max(16, int(np.ceil(area(g) / spacing**2)))
        out.setdefault(g.link, []).append(sample_surface(g, n, rng))
    return {k: np.concatenate(v) for k, v in out.items()}
