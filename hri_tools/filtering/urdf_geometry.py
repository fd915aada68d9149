"""The URDF's collision geometry (box, cylinder, sphere) and points sampled on it.

Used to check whether the bounding shapes cover the robot's real geometry (the
stand-in has motor housings, flanges and tool boxes that stick out of the link
radii). Meshes are not supported: a mesh element raises :class:`FilterError`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hri_tools.filtering.errors import FilterError
from hri_tools.geometry.transforms import homogeneous, rpy_to_matrix, transform_points

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Primitive:
    """A collision primitive in its link's frame: ``kind`` box (size = 3 edge
    lengths), cylinder (radius, length; axis z) or sphere (radius)."""

    link: str
    kind: str
    origin: Array  # 4×4, primitive frame in link frame
    size: tuple[float, ...]

    @property
    def area(self) -> float:
        """Surface area (m²)."""
        if self.kind == "box":
            x, y, z = self.size
            return 2.0 * (x * y + y * z + x * z)
        if self.kind == "cylinder":
            r, h = self.size
            return 2.0 * np.pi * r * (r + h)
        (r,) = self.size
        return 4.0 * np.pi * r * r


def _floats(text: str | None, n: int, where: str) -> list[float]:
    try:
        vals = [float(x) for x in (text or " ".join(["0"] * n)).split()]
    except ValueError:
        raise FilterError(f"{where}: not {n} numbers: {text!r}") from None
    if len(vals) != n:
        raise FilterError(f"{where}: expected {n} numbers, got {text!r}")
    return vals


def collision_geometry(urdf: str | Path) -> list[Primitive]:
    """Every ``<collision>`` primitive of a URDF file, in file order."""
    path = Path(urdf)
    try:
        root = ET.fromstring(path.read_text())
    except (OSError, ET.ParseError) as exc:
        raise FilterError(f"{path}: cannot read URDF: {exc}") from None
    out = []
    for link in root.findall("link"):
        name = link.get("name", "")
        for col in link.findall("collision"):
            where = f"{path}: link {name!r} collision"
            o = col.find("origin")
            xyz = _floats(o.get("xyz") if o is not None else None, 3, f"{where} xyz")
            rpy = _floats(o.get("rpy") if o is not None else None, 3, f"{where} rpy")
            T = homogeneous(rpy_to_matrix(rpy), xyz)
            g = col.find("geometry")
            shape = g[0] if g is not None and len(g) else None
            if shape is None:
                raise FilterError(f"{where}: no geometry")
            if shape.tag == "box":
                out.append(Primitive(name, "box", T, tuple(_floats(shape.get("size"), 3, where))))
            elif shape.tag == "cylinder":
                size = (float(shape.get("radius", "nan")), float(shape.get("length", "nan")))
                out.append(Primitive(name, "cylinder", T, size))
            elif shape.tag == "sphere":
                out.append(Primitive(name, "sphere", T, (float(shape.get("radius", "nan")),)))
            else:
                raise FilterError(f"{where}: geometry <{shape.tag}> is not supported")
    return out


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


def sample_surface(prim: Primitive, n: int, rng: np.random.Generator) -> Array:
    """``n`` points uniformly on the primitive's surface, in its link's frame."""
    local = {"box": _box, "cylinder": _cylinder, "sphere": _sphere}[prim.kind](prim.size, n, rng)
    return transform_points(prim.origin, local)


def sample_links(prims: list[Primitive], spacing: float = 0.01,
                 seed: int = 0) -> dict[str, Array]:
    """Surface points of every link (link frame), about one per spacing² of area."""
    rng = np.random.default_rng(seed)
    out: dict[str, list[Array]] = {}
    for p in prims:
        n = max(16, int(np.ceil(p.area / spacing**2)))
        out.setdefault(p.link, []).append(sample_surface(p, n, rng))
    return {k: np.concatenate(v) for k, v in out.items()}
