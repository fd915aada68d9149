"""A URDF's link geometry (box, cylinder, sphere, capsule, mesh) as meshes in the link frame.

The one reader of URDF geometry (``hri robot shapes`` and the filter's coverage
check use it). Each link's ``<collision>`` elements are read; a link with none falls
back to its ``<visual>`` elements (reported as ``source = "visual"``). Mesh file
names may be ``file://`` paths, paths relative to the URDF's folder, or
``package://PKG/path``, looked up (first existing file wins) as

1. ``E/path`` for each entry ``E`` of ``ROS_PACKAGE_PATH`` that is named ``PKG``,
   and ``E/PKG/path`` for every entry;
2. then, for the URDF's folder and each of its parent folders ``F``: ``F/path`` when
   ``F`` is named ``PKG`` (the URDF inside its package), and ``F/PKG/path`` (the
   package beside the URDF; pybullet_data's ``package://meshes/...`` is found so).

``scale`` applies per axis. Meshes are read through trimesh. Primitives become
*circumscribed* polyhedra (every face at or outside the true surface), so that a
convex shape holding the polyhedron's vertices also holds the primitive.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hri_tools.geometry.transforms import homogeneous, rpy_to_matrix
from hri_tools.robot.errors import RobotError
from hri_tools.robot.urdf import floats, read_urdf_text, urdf_root

if TYPE_CHECKING:
    import trimesh

Array = NDArray[np.float64]

KINDS = ("box", "cylinder", "sphere", "capsule", "mesh")
_SIDES = 64  # polygon sides of a circumscribed circle
_SUBDIVISIONS = 3  # icosphere refinement of a circumscribed sphere


class MeshError(RobotError):
    """A mesh file of a URDF that is missing or cannot be read; ``.path`` names it."""

    def __init__(self, message: str, path: str) -> None:
        super().__init__(message)
        self.path = path


@dataclass(frozen=True)
class Geometry:
    """One geometry element of a link, in the link's frame.

    ``origin``: 4×4 pose of the element in the link frame; ``size``: box edge lengths
    (m), cylinder/capsule (radius, length) with the axis along z, sphere (radius,);
    ``mesh``: the resolved file and ``scale`` its per-axis scale; ``source``:
    ``collision`` or ``visual``.
    """

    link: str
    kind: str
    origin: Array
    size: tuple[float, ...]
    mesh: Path | None
    scale: tuple[float, float, float]
    source: str


def _positive(el: ET.Element, name: str, where: str) -> float:
    text = el.get(name)
    try:
        v = float(text) if text is not None else float("nan")
    except ValueError:
        v = float("nan")
    if not v > 0 or not np.isfinite(v):
        raise RobotError(f"{where}: <{el.tag}> needs a positive {name!r}, got {text!r}")
    return v


def mesh_candidates(filename: str, urdf: Path) -> list[Path]:
    """Where a URDF mesh ``filename`` is looked for, in order (module docstring)."""
    base = urdf.resolve().parent
    if filename.startswith("file://"):
        return [Path(filename[len("file://"):])]
    if not filename.startswith("package://"):
        p = Path(filename)
        return [p if p.is_absolute() else base / p]
    rest = Path(filename[len("package://"):])
    pkg, inner = rest.parts[0], Path(*rest.parts[1:]) if len(rest.parts) > 1 else None
    out: list[Path] = []
    for folder in [Path(e) for e in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep)
                   if e]:
        out += [folder / inner] if inner is not None and folder.name == pkg else []
        out.append(folder / rest)
    for folder in (base, *base.parents):
        out += [folder / inner] if inner is not None and folder.name == pkg else []
        out.append(folder / rest)
    return out


def resolve_mesh(filename: str, urdf: Path) -> Path:
    """The file a URDF mesh ``filename`` names; :class:`MeshError` if none exists."""
    candidates = mesh_candidates(filename, urdf)
    for c in candidates:
        if c.is_file():
            return c
    raise MeshError(f"{urdf}: mesh file {filename!r} not found (looked at {candidates[0]}"
                    + (f" and {len(candidates) - 1} more places)" if len(candidates) > 1
                       else ")"), filename)


def _element(el: ET.Element, link: str, source: str, urdf: Path) -> Geometry:
    where = f"{urdf}: link {link!r} {source}"
    o = el.find("origin")
    xyz = floats(o.get("xyz") if o is not None else None, 3, f"{where} origin xyz")
    rpy = floats(o.get("rpy") if o is not None else None, 3, f"{where} origin rpy")
    T = homogeneous(rpy_to_matrix(rpy), xyz)
    g = el.find("geometry")
    shape = g[0] if g is not None and len(g) else None
    if shape is None:
        raise RobotError(f"{where}: no geometry")
    unit = (1.0, 1.0, 1.0)
    if shape.tag == "box":
        size = tuple(float(v) for v in floats(shape.get("size"), 3, f"{where} box size", -1.0))
        if not all(v > 0 for v in size):
            raise RobotError(f"{where}: box size must be three positive numbers")
        return Geometry(link, "box", T, size, None, unit, source)
    if shape.tag in ("cylinder", "capsule"):
        size = (_positive(shape, "radius", where), _positive(shape, "length", where))
        return Geometry(link, shape.tag, T, size, None, unit, source)
    if shape.tag == "sphere":
        return Geometry(link, "sphere", T, (_positive(shape, "radius", where),), None, unit,
                        source)
    if shape.tag == "mesh":
        name = shape.get("filename")
        if not name:
            raise RobotError(f"{where}: <mesh> needs a filename")
        sx, sy, sz = (float(v) for v in floats(shape.get("scale"), 3, f"{where} mesh scale", 1.0))
        return Geometry(link, "mesh", T, (), resolve_mesh(name, urdf), (sx, sy, sz), source)
    raise RobotError(f"{where}: geometry <{shape.tag}> is not one of {', '.join(KINDS)}")


def link_geometry(urdf: str | Path) -> dict[str, list[Geometry]]:
    """Every link's collision geometry (its visual geometry where it has none), by link
    in file order; links with neither are left out."""
    path = Path(urdf)
    root = urdf_root(read_urdf_text(path), str(path))
    out: dict[str, list[Geometry]] = {}
    for link in root.findall("link"):
        name = link.get("name", "")
        for source in ("collision", "visual"):
            elements = link.findall(source)
            if elements:
                out[name] = [_element(e, name, source, path) for e in elements]
                break
    return out


def _circumscribed_sphere(radius: float) -> Array:
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=_SUBDIVISIONS, radius=1.0)
    inner = float(np.min(np.abs(np.einsum("ij,ij->i", ico.face_normals,
                                          ico.vertices[ico.faces[:, 0]]))))
    return np.asarray(ico.vertices) * (radius / inner)


def _circle(radius: float, z: float) -> Array:
    phi = 2 * np.pi * np.arange(_SIDES) / _SIDES
    r = radius / np.cos(np.pi / _SIDES)
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.full(_SIDES, z)], axis=1)


def _primitive_points(g: Geometry) -> Array:
    if g.kind == "box":
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return 0.5 * corners * np.array(g.size)
    if g.kind == "sphere":
        return _circumscribed_sphere(g.size[0])
    r, h = g.size
    if g.kind == "cylinder":
        return np.concatenate([_circle(r, -h / 2), _circle(r, h / 2)])
    ball = _circumscribed_sphere(r)
    shift = np.array([0.0, 0.0, h / 2])
    return np.concatenate([ball - shift, ball + shift])


def geometry_mesh(g: Geometry) -> trimesh.Trimesh:
    """The element as a ``trimesh.Trimesh`` in the link frame (a mesh file scaled and
    placed; a primitive as its circumscribed convex polyhedron)."""
    import trimesh

    if g.kind == "mesh":
        if g.mesh is None:
            raise MeshError(f"link {g.link!r}: mesh element without a file", "")
        try:
            mesh = trimesh.load(str(g.mesh), force="mesh", process=False)
        except Exception as exc:  # trimesh raises many kinds
            raise MeshError(f"{g.mesh}: cannot read mesh: {exc}", str(g.mesh)) from None
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise MeshError(f"{g.mesh}: mesh has no triangles", str(g.mesh))
        vertices = np.asarray(mesh.vertices, dtype=float) * np.array(g.scale)
        mesh = trimesh.Trimesh(vertices, np.asarray(mesh.faces), process=False)
    else:
        hull = hull_mesh(_primitive_points(g))
        if hull is None:
            raise RobotError(f"link {g.link!r}: {g.kind} of size {g.size} has no volume")
        mesh = hull
    mesh.apply_transform(g.origin)
    return mesh


def hull_mesh(points: Array) -> trimesh.Trimesh | None:
    """The convex hull of ``points`` (N, 3) as a ``trimesh.Trimesh`` (qhull), or None
    when the points are flat."""
    import trimesh
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        return None
    return trimesh.Trimesh(np.asarray(points, dtype=float), hull.simplices, process=False)


def link_mesh(geoms: list[Geometry]) -> trimesh.Trimesh:
    """All elements of one link as one ``trimesh.Trimesh`` in the link frame."""
    import trimesh

    meshes = [geometry_mesh(g) for g in geoms]
    return meshes[0] if len(meshes) == 1 else trimesh.util.concatenate(meshes)


def link_hulls(geoms: list[Geometry]) -> trimesh.Trimesh:
    """The convex hull of each element of one link, as one ``trimesh.Trimesh`` (link
    frame): what a physics engine collides with for a mesh, and what the fit holds
    (a flat element stays as it is)."""
    import trimesh

    hulls = []
    for g in geoms:
        mesh = geometry_mesh(g)
        hull = hull_mesh(np.asarray(mesh.vertices))
        hulls.append(mesh if hull is None else hull)  # a flat element: its own triangles
    return hulls[0] if len(hulls) == 1 else trimesh.util.concatenate(hulls)


def _obj_sections(path: Path) -> tuple[Array, list[NDArray[np.intp]]] | None:
    """A Wavefront OBJ file's vertices (file units) and the vertex indices each of its
    ``o``/``g`` sections' faces use, or None for one section (or another format):
    Bullet's URDF loader makes a file of several a compound of one convex hull per
    section (a V-HACD decomposition, as pybullet_data's xArm ships)."""
    if path.suffix.lower() != ".obj":
        return None
    vertices: list[list[float]] = []
    sections: list[list[int]] = [[]]
    with open(path, encoding="utf-8", errors="replace") as f:
        for n, line in enumerate(f, 1):
            tag, _, rest = line.partition(" ")
            try:
                if tag == "v":
                    vertices.append([float(x) for x in rest.split()[:3]])
                elif tag in ("o", "g"):
                    if sections[-1]:
                        sections.append([])
                elif tag == "f":
                    for item in rest.split():
                        i = int(item.split("/")[0])
                        sections[-1].append(i - 1 if i > 0 else len(vertices) + i)
            except ValueError:
                raise MeshError(f"{path}: line {n}: not a number where OBJ has one",
                                str(path)) from None
    pieces = [np.unique(np.array(s, dtype=np.intp)) for s in sections if s]
    if len(pieces) < 2:
        return None
    v = np.array(vertices, dtype=float).reshape(-1, 3)
    if not np.isfinite(v).all() or any(p.min() < 0 or p.max() >= len(v) for p in pieces):
        raise MeshError(f"{path}: a face refers to no vertex, or a vertex is not finite",
                        str(path))
    return v, pieces


def geometry_pieces(g: Geometry) -> list[Array]:
    """The element's convex pieces as Bullet collides them, each as its vertices (m,
    link frame): one (:func:`geometry_mesh`'s), or one per section of a multi-object
    OBJ mesh (:func:`_obj_sections`), scaled and placed as :func:`geometry_mesh` does."""
    found = _obj_sections(Path(g.mesh)) if g.kind == "mesh" and g.mesh is not None else None
    if found is None:
        return [np.asarray(geometry_mesh(g).vertices, dtype=float)]
    v, pieces = found
    v = v * np.array(g.scale) @ g.origin[:3, :3].T + g.origin[:3, 3]
    return [v[p] for p in pieces]
