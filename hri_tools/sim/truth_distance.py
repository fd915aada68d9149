"""Ground-truth robot-obstacle distances, compiled: the primitives and the result
(this module), every colliding link × every obstacle in one call
(:class:`hri_tools.sim.truth_query.CompiledDistances`,
:func:`hri_tools.sim.truth_kernels.link_obstacle_distances`), exact between the
primitives (:mod:`hri_tools.geometry.convex_distance`); and the pybullet reference
(:func:`bullet_distances`).

The robot's primitives come from its URDF's ``<collision>`` elements (the ones
pybullet collides with; a link with none has no distance): a box, a cylinder, a
sphere (a point swept by its radius), a capsule (a segment swept by its radius),
and a mesh as the convex hull of its vertices (scaled), which is what Bullet
collides with for a mesh of a moving link. They ride on the link frames of the
model's compiled forward kinematics, so a query reads nothing back from pybullet
for the robot. The obstacles' primitives come from pybullet's collision shape data
of their bodies (sphere, box, capsule, cylinder: the shapes of
:func:`hri_tools.sim.obstacles.make_body`), placed each query by the bodies' poses:
given by the obstacles themselves (a scene's, as set in pybullet, then turned into
what pybullet stores, :func:`~hri_tools.sim.truth_kernels.stored_poses`), or read back
from pybullet. Nothing is read from pybullet, nor written, unless a pair is left to
it (below).

What stays with pybullet (``getClosestPoints``, for those pairs only, documented in
docs/simulation.md):

- a link whose *core* overlaps an obstacle's core (:func:`primitive_distance`'s
  ``overlap``: a cylinder inside the operator's torso, say), where GJK gives no
  penetration depth: Bullet's depth (EPA) is used for that link × obstacle;
- an obstacle body of another shape (a mesh, a plane): that obstacle, every link.

A sphere or capsule obstacle that penetrates a link while its core (centre or
segment) stays outside is exact here, depth included.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hri_tools.geometry import convex_distance as cd
from hri_tools.robot.collision import geometry_pieces, link_geometry
from hri_tools.sim._bullet import Bullet
from hri_tools.sim.errors import SimError

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class Primitives:
    """A set of N convex primitives (:mod:`~hri_tools.geometry.convex_distance`).

    ``kind`` (N,) the core's kind; ``params`` (N, 3) its sizes (m, own frame);
    ``radius`` (N,) the swept sphere's radius (m); ``local`` (N, 4, 4) the pose of
    the primitive's own frame in its owner's frame (a link's URDF frame, an obstacle
    body's base frame); ``owner`` (N,) the owner's index (a row of the distance
    table: a colliding link, an obstacle); ``frame`` (N,) the index of the frame it
    rides on (a link of ``RobotModel.tree_links``, an obstacle body); ``verts`` (M, 3)
    the hulls' vertices (m, own frame), ``start``/``count`` (N,) each one's slice;
    ``bound`` (N,) the radius (m) of a ball about the own frame's origin holding the
    primitive, for culling."""

    kind: IntArray
    params: Array
    radius: Array
    local: Array
    owner: IntArray
    frame: IntArray
    verts: Array
    start: IntArray
    count: IntArray
    bound: Array


@dataclass(frozen=True)
class Distances:
    """Ground-truth distances (m) from each robot link with collision geometry
    to each obstacle, ``d[i, k]`` (negative when penetrating, ``inf`` beyond the
    query range), with the closest points in the base frame."""

    links: tuple[str, ...]
    obstacles: tuple[str, ...]
    d: Array
    on_robot: Array
    on_obstacle: Array

    def minimum(self) -> Array:
        """Per obstacle: the distance to the nearest link."""
        if self.d.size == 0:
            return np.full(len(self.obstacles), np.inf)
        return self.d.min(axis=0)


def bullet_distances(bullet: Bullet, *, body: int, link_index: dict[str, int],
                     links: tuple[str, ...], obstacle_bodies: list[int],
                     rows: NDArray[np.intp] | None, max_distance: float, column: int,
                     d: Array, pa: Array, pb: Array) -> None:
    """The reference: pybullet's ``getClosestPoints`` from robot ``body``'s links
    ``links[i]`` for i in ``rows`` (all when None; ``link_index``: name → pybullet
    link index) to the bodies of one obstacle within ``max_distance`` (m), the least
    per link into column ``column`` of ``d`` (m), ``pa``, ``pb`` (closest points, base
    frame), overwriting those rows (``inf``/NaN where none is in range)."""
    p, cid = bullet.p, bullet.cid
    row = {link_index[n]: i for i, n in enumerate(links)}
    wanted = range(len(links)) if rows is None else [int(i) for i in rows]
    best: dict[int, tuple] = {}
    for other in obstacle_bodies:
        if rows is None:
            contacts = p.getClosestPoints(body, other, max_distance, physicsClientId=cid)
        else:
            contacts = [c for i in wanted for c in p.getClosestPoints(
                body, other, max_distance, linkIndexA=link_index[links[i]],
                physicsClientId=cid)]
        for c in contacts:
            i = row.get(c[3])
            if i is not None and (i not in best or c[8] < best[i][8]):
                best[i] = c
    for i in wanted:
        c = best.get(i)
        d[i, column] = np.inf if c is None else c[8]
        pa[i, column] = np.nan if c is None else c[5]
        pb[i, column] = np.nan if c is None else c[6]


def pack_primitives(rows: list[tuple[int, Array, float, Array, int, int, Array | None]]
                    ) -> Primitives:
    """Primitives from (kind, params, radius, local, owner, frame, hull vertices)."""
    verts: list[Array] = []
    start, count, bound = [], [], []
    n_verts = 0
    for kind, params, radius, _, _, _, hull in rows:
        if hull is not None:
            verts.append(hull)
            start.append(n_verts)
            count.append(len(hull))
            n_verts += len(hull)
            core = float(np.max(np.linalg.norm(hull, axis=1)))
        else:
            start.append(0)
            count.append(0)
            core = {cd.POINT: 0.0, cd.SEGMENT: params[0], cd.BOX: float(np.linalg.norm(params)),
                    cd.CYLINDER: float(np.hypot(params[0], params[1]))}[kind]
        bound.append(core + radius)
    n = len(rows)
    return Primitives(
        kind=np.array([r[0] for r in rows], dtype=np.int64),
        params=np.array([r[1] for r in rows], dtype=float).reshape(n, 3),
        radius=np.array([r[2] for r in rows], dtype=float),
        local=np.ascontiguousarray(np.array([r[3] for r in rows], dtype=float).reshape(n, 4, 4)),
        owner=np.array([r[4] for r in rows], dtype=np.int64),
        frame=np.array([r[5] for r in rows], dtype=np.int64),
        verts=np.ascontiguousarray(np.concatenate(verts) if verts else np.zeros((1, 3))),
        start=np.array(start, dtype=np.int64), count=np.array(count, dtype=np.int64),
        bound=np.array(bound, dtype=float))


def robot_primitives(urdf: str | Path, links: tuple[str, ...], tree_links: tuple[str, ...]
                     ) -> Primitives:
    """The primitives of the ``<collision>`` elements of ``links`` (owner: the index in
    ``links``; frame: the index in ``tree_links``, the model's FK order) in ``urdf``.
    A mesh becomes the convex hull of its scaled vertices, centred on their mean; one
    hull per section of a multi-object OBJ (as Bullet loads it: :func:`geometry_pieces`)."""
    geoms = link_geometry(urdf)
    rows: list[tuple[int, Array, float, Array, int, int, Array | None]] = []
    for row, name in enumerate(links):
        elements = [g for g in geoms.get(name, []) if g.source == "collision"]
        if not elements:
            raise SimError(f"{urdf}: link {name!r} collides in pybullet but has no "
                           "<collision> element")
        frame = tree_links.index(name)
        for g in elements:
            zero = np.zeros(3)
            if g.kind == "box":
                rows.append((cd.BOX, 0.5 * np.array(g.size), 0.0, g.origin, row, frame, None))
            elif g.kind == "cylinder":
                r, length = g.size
                rows.append((cd.CYLINDER, np.array([r, length / 2, 0.0]), 0.0, g.origin, row,
                             frame, None))
            elif g.kind == "sphere":
                rows.append((cd.POINT, zero, g.size[0], g.origin, row, frame, None))
            elif g.kind == "capsule":
                r, length = g.size
                rows.append((cd.SEGMENT, np.array([length / 2, 0.0, 0.0]), r, g.origin, row,
                             frame, None))
            else:  # a mesh: each piece's hull vertices, in the link frame, about their mean
                from scipy.spatial import ConvexHull, QhullError

                for v in geometry_pieces(g):
                    with contextlib.suppress(QhullError, ValueError):  # flat: keep them all
                        v = v[ConvexHull(v).vertices]
                    centre = v.mean(axis=0)
                    local = np.eye(4)
                    local[:3, 3] = centre
                    rows.append((cd.HULL, zero, 0.0, local, row, frame, v - centre))
    return pack_primitives(rows)


def bullet_pose_matrix(position: tuple[float, ...], quaternion: tuple[float, ...]) -> Array:
    """4×4 from a pybullet position and (x, y, z, w) quaternion."""
    x, y, z, w = quaternion
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    T[:3, 3] = position
    return T


def obstacle_primitive(shape: tuple) -> tuple[int, Array, float] | None:
    """(kind, params, radius) of one pybullet ``getCollisionShapeData`` entry, or None
    for a shape without an exact primitive here (mesh, plane)."""
    geom, dims = shape[2], shape[3]
    if geom == 2:  # GEOM_SPHERE: (radius, ...)
        return cd.POINT, np.zeros(3), float(dims[0])
    if geom == 3:  # GEOM_BOX: full extents
        return cd.BOX, 0.5 * np.array(dims[:3], dtype=float), 0.0
    if geom == 4:  # GEOM_CYLINDER: (height, radius)
        return cd.CYLINDER, np.array([dims[1], dims[0] / 2, 0.0]), 0.0
    if geom == 7:  # GEOM_CAPSULE: (height between the cap centres, radius)
        return cd.SEGMENT, np.array([dims[0] / 2, 0.0, 0.0]), float(dims[1])
    return None
