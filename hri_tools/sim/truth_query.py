"""The compiled ground truth of one plant: its queries (:class:`CompiledDistances`),
pybullet for the pairs they leave to it; the model and the primitives are
:mod:`hri_tools.sim.truth_distance`'s."""

from __future__ import annotations

from collections.abc import Callable, Collection
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from hri_tools.sim._bullet import Bullet
from hri_tools.sim.errors import SimError
from hri_tools.sim.truth_distance import (
    Distances,
    Primitives,
    bullet_distances,
    bullet_pose_matrix,
    obstacle_primitive,
    pack_primitives,
)
from hri_tools.sim.truth_kernels import (
    least_link_obstacle_distances,
    link_obstacle_distances,
    stored_poses,
)

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]


class LeastDistances(NamedTuple):
    """The least ground-truth distance (m; ``inf`` when no obstacle is in range) over
    every colliding link (``robot``; NaN when not asked for) and over a subset of them
    (``links``)."""

    robot: float
    links: float


class CompiledDistances:
    """The compiled ground truth of one plant: the robot's primitives (``robot``, owner
    = row of ``Distances.links``, ``rows`` of them) and the obstacles registered by
    :meth:`set_obstacles` (pybullet bodies of ``bullet``), queried by :meth:`query`;
    :meth:`closest` completes a query with pybullet where it leaves pairs to it,
    :meth:`least` gives only the least distance of groups of links, and
    :meth:`reference` is pybullet's alone. ``body`` the robot's pybullet body,
    ``link_index`` link name → pybullet link index, ``links`` the colliding links (the
    rows); ``sync`` brings pybullet's copy of the scene (robot and obstacles) up to date,
    and is called before pybullet is read (the reference, the pairs left to it, obstacle
    poses read back)."""

    def __init__(self, *, bullet: Bullet, robot: Primitives, body: int,
                 link_index: dict[str, int], links: tuple[str, ...],
                 sync: Callable[[], None]) -> None:
        self._bullet = bullet
        self._p = bullet.p
        self._cid = bullet.cid
        self._sync = sync
        self.robot = robot
        self.body = body
        self.link_index = link_index
        self.links = links
        self.rows = len(links)
        self._obstacle_bodies: list[list[int]] = []
        self._names: tuple[str, ...] = ()
        self.obstacles: Primitives | None = None
        #: every obstacle body, in registration order (the rows of ``body_poses``)
        self.bodies: list[int] = []
        self.n_obstacles = 0
        #: obstacles with a body of a shape that has no primitive here: pybullet's
        self.unsupported: tuple[int, ...] = ()
        self._overlap = np.zeros((self.rows, 0), dtype=np.bool_)
        #: least_distances: each row's group (0: in ``links``, 1: not, −1: not asked
        #: for), per set of links and whether the whole robot is asked for
        self._groups: dict[tuple[frozenset[str], bool], IntArray] = {}

    def set_obstacles(self, obstacles: list[tuple[str, list[int]]]) -> None:
        """Read the collision shapes of every obstacle's bodies (owner: the obstacle's
        index; frame: the body's index in :attr:`bodies`, all the obstacles' bodies in
        order)."""
        p, cid = self._p, self._cid
        self._obstacle_bodies = [list(b) for _, b in obstacles]
        self._names = tuple(n for n, _ in obstacles)
        rows: list[tuple[int, Array, float, Array, int, int, Array | None]] = []
        self.bodies = [b for _, bodies in obstacles for b in bodies]
        unsupported = []
        frame = 0
        for k, (_, bodies) in enumerate(obstacles):
            shapes = [p.getCollisionShapeData(body, -1, physicsClientId=cid) for body in bodies]
            prims = [[obstacle_primitive(s) for s in sh] for sh in shapes]
            if any(not sh or None in pr for sh, pr in zip(shapes, prims, strict=True)):
                # pybullet measures the whole obstacle: none of its bodies gets rows here
                unsupported.append(k)
                frame += len(bodies)
                continue
            for sh, pr in zip(shapes, prims, strict=True):
                for s, prim in zip(sh, pr, strict=True):
                    assert prim is not None
                    kind, params, radius = prim
                    rows.append((kind, params, radius, bullet_pose_matrix(s[5], s[6]), k,
                                 frame, None))
                frame += 1
        self.obstacles = pack_primitives(rows) if rows else None
        self.n_obstacles = len(obstacles)
        self._overlap = np.zeros((self.rows, self.n_obstacles), dtype=np.bool_)  # least's
        self.unsupported = tuple(unsupported)

    def _poses(self, body_poses: Array | None) -> tuple[Array, bool]:
        """(every obstacle body's pose (B, 7), whether as set rather than as stored):
        ``body_poses`` as set in pybullet for the first of :attr:`bodies` (a scene's
        own obstacles, registered first; all of them, usually), the others read back
        from pybullet (all when None)."""
        given = 0 if body_poses is None else len(body_poses)
        if body_poses is not None:
            poses = np.asarray(body_poses, dtype=float)
            if poses.ndim != 2 or poses.shape[1] != 7 or given > len(self.bodies):
                raise SimError(f"obstacle body poses: expected at most {len(self.bodies)} "
                               f"rows of 7, got shape {poses.shape}")
            if given == len(self.bodies):
                return poses, True
        self._sync()
        p, cid = self._p, self._cid
        read = np.array([(*pos, *orn) for pos, orn in
                         (p.getBasePositionAndOrientation(b, physicsClientId=cid)
                          for b in self.bodies[given:])], dtype=float).reshape(-1, 7)
        if body_poses is None:
            return read, False
        return np.concatenate([stored_poses(poses), read]), False

    def _args(self, link_poses: Array, body_poses: Array | None) -> tuple:
        """The kernels' arguments up to the obstacles' bounds (obstacles present)."""
        poses, as_set = self._poses(body_poses)
        r, o = self.robot, self.obstacles
        assert o is not None
        return (link_poses, poses, as_set, r.kind, r.params, r.radius, r.local, r.owner,
                r.frame, r.verts, r.start, r.count, r.bound, o.kind, o.params, o.radius,
                o.local, o.owner, o.frame, o.bound)

    def query(self, link_poses: Array, max_distance: float, body_poses: Array | None = None
              ) -> tuple[Array, Array, Array, NDArray[np.bool_]]:
        """(d, on_robot, on_obstacle, overlap) as :func:`link_obstacle_distances`
        writes them, for the robot at ``link_poses`` (the model's link frames, (L, 4, 4),
        base frame) and the obstacle bodies at ``body_poses`` ((B, 7) for
        :attr:`bodies`: position (m) and (x, y, z, w) quaternion as set in pybullet,
        base frame) or, when None, where pybullet has them now."""
        rows, K = self.rows, self.n_obstacles
        d = np.empty((rows, K))
        pa = np.empty((rows, K, 3))
        pb = np.empty((rows, K, 3))
        overlap = np.zeros((rows, K), dtype=np.bool_)
        if self.obstacles is None:
            d.fill(np.inf)
            pa.fill(np.nan)
            pb.fill(np.nan)
            return d, pa, pb, overlap
        link_obstacle_distances(*self._args(link_poses, body_poses), float(max_distance),
                                d, pa, pb, overlap)
        return d, pa, pb, overlap

    def _pybullet(self, k: int, rows: NDArray[np.intp] | None, max_distance: float,
                  d: Array, pa: Array, pb: Array) -> None:
        self._sync()
        bullet_distances(self._bullet, body=self.body, link_index=self.link_index,
                         links=self.links, obstacle_bodies=self._obstacle_bodies[k],
                         rows=rows, max_distance=max_distance, column=k, d=d, pa=pa, pb=pb)

    def closest(self, link_poses: Array, max_distance: float,
                body_poses: Array | None = None) -> Distances:
        """:meth:`query`, with pybullet's distance for the pairs it leaves: every link
        to an obstacle of another shape, and a link whose core overlaps an obstacle's
        (pybullet's copy of the scene is synced first, for those only)."""
        d, pa, pb, overlap = self.query(link_poses, max_distance, body_poses)
        for k in range(self.n_obstacles):
            if k in self.unsupported:
                self._pybullet(k, None, max_distance, d, pa, pb)
            elif overlap[:, k].any():
                self._pybullet(k, np.flatnonzero(overlap[:, k]), max_distance, d, pa, pb)
        return Distances(self.links, self._names, d, pa, pb)

    def least(self, link_poses: Array, max_distance: float, group: IntArray, n_groups: int,
              body_poses: Array | None = None) -> Array:
        """Per group of links (``group`` (rows,): each row's group in [0, ``n_groups``),
        −1 for none), the least distance (m) of :meth:`closest`'s ``d`` over its links
        and every obstacle (``inf`` when none is in range), bit for bit, without the
        per-link table: :func:`least_link_obstacle_distances`, with pybullet for the
        pairs it leaves. Arguments as :meth:`query`'s."""
        least = np.full(n_groups, np.inf)
        rows, K = self.rows, self.n_obstacles
        overlap = self._overlap
        overlapping = False
        if self.obstacles is not None:
            overlapping = least_link_obstacle_distances(
                *self._args(link_poses, body_poses), group, float(max_distance), least,
                overlap)
        if overlapping or self.unsupported:
            left = [k for k in range(K) if k in self.unsupported or overlap[:, k].any()]
            d = np.full((rows, K), np.inf)
            pa = np.full((rows, K, 3), np.nan)
            pb = np.full((rows, K, 3), np.nan)
            for k in left:
                self._pybullet(k, None if k in self.unsupported
                               else np.flatnonzero(overlap[:, k]), max_distance, d, pa, pb)
            for i in range(rows):
                if group[i] >= 0:
                    least[group[i]] = min(least[group[i]], float(d[i].min()))
        return least

    def least_distances(self, links: Collection[str], max_distance: float, *,
                        link_poses: Array | None, body_poses: Array | None = None,
                        robot: bool = True) -> LeastDistances:
        """The least of ``d`` over every row (``robot``: else not computed, NaN) and over
        the rows of ``links`` (names; others ignored): :meth:`least` for the robot at
        ``link_poses``, or, when None, from pybullet's :meth:`reference`. Other arguments
        as :meth:`query`'s."""
        key = (frozenset(links), robot)
        group = self._groups.get(key)
        if group is None:  # the other rows: group 1, or none (−1) without ``robot``
            group = self._groups[key] = np.array(
                [0 if n in key[0] else 1 if robot else -1 for n in self.links],
                dtype=np.int64)
        if link_poses is None:
            d = self.reference(max_distance).d
            least = np.array([d[group == g].min() if (group == g).any() and d.size
                              else np.inf for g in (0, 1)])
        else:
            least = self.least(link_poses, max_distance, group, 2, body_poses)
        chain, rest = float(least[0]), float(least[1])
        return LeastDistances(min(chain, rest) if robot else float("nan"), chain)

    def reference(self, max_distance: float) -> Distances:
        """pybullet's ``getClosestPoints`` on every link × obstacle body (pybullet's copy
        of the scene, synced first)."""
        shape = (self.rows, len(self._obstacle_bodies))
        d = np.full(shape, np.inf)
        pa = np.full((*shape, 3), np.nan)
        pb = np.full((*shape, 3), np.nan)
        for k in range(shape[1]):
            self._pybullet(k, None, max_distance, d, pa, pb)
        return Distances(self.links, self._names, d, pa, pb)
