"""The whole robot: every link frame of the tree, named chains, bounding segments."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.config import RobotConfig, Segment
from hri_tools.robot import kernels
from hri_tools.robot.chain import Chain
from hri_tools.robot.errors import RobotError
from hri_tools.robot.stand_in import URDF_PATH
from hri_tools.robot.urdf import Joint, RobotDescription, load_urdf

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Segments:
    """Bounding segments at one configuration: endpoints (K, 2, 3), radii (K,),
    names and the link each one rides on."""

    names: tuple[str, ...]
    links: tuple[str, ...]
    ends: Array
    radii: Array


class RobotModel:
    """A URDF tree with its movable joints in file order and its named chains."""

    def __init__(self, desc: RobotDescription, config: RobotConfig | None = None) -> None:
        self.config = config if config is not None else RobotConfig()
        self.description = desc
        self.name = desc.name
        children = {j.child for j in desc.joints}
        roots = [ln for ln in desc.links if ln not in children]
        if len(roots) != 1:
            raise RobotError(f"{desc.source}: expected one root link, found {roots}")
        self.root = roots[0]
        by_parent: dict[str, list[Joint]] = {}
        for j in desc.joints:
            by_parent.setdefault(j.parent, []).append(j)
        order: list[Joint] = []
        stack = [self.root]
        while stack:
            link = stack.pop(0)
            for j in by_parent.get(link, []):
                order.append(j)
                stack.append(j.child)
        self._order = tuple(order)
        link_index = {self.root: 0}
        for j in order:
            link_index[j.child] = len(link_index)
        self._tree_links = tuple(link_index)
        movable_index = {j.name: i for i, j in enumerate(j for j in desc.joints if j.movable)}
        self._tree = (
            np.array([link_index[j.parent] for j in order], dtype=np.int64),
            np.array([link_index[j.child] for j in order], dtype=np.int64),
            np.ascontiguousarray(np.array([j.origin for j in order]).reshape(-1, 4, 4)),
            np.ascontiguousarray(np.array([j.axis for j in order]).reshape(-1, 3)),
            np.array([0 if not j.movable else 2 if j.type == "prismatic" else 1
                      for j in order], dtype=np.int64),
            np.array([movable_index.get(j.name, 0) for j in order], dtype=np.int64))
        movable = [j for j in desc.joints if j.movable]
        self.joints: tuple[Joint, ...] = tuple(movable)
        self.joint_names: tuple[str, ...] = tuple(j.name for j in movable)
        self._index = {n: i for i, n in enumerate(self.joint_names)}
        self.n = len(movable)
        self.lower = np.array([j.lower for j in movable])
        self.upper = np.array([j.upper for j in movable])
        self.velocity = np.array([j.velocity for j in movable])
        self.links: tuple[str, ...] = desc.links
        self._chains: dict[str, Chain] = {}

    # ------------------------------------------------------------------ chains
    @property
    def chain_names(self) -> tuple[str, ...]:
        """Names of the configured chains."""
        return tuple(self.config.chains)

    def chain(self, name: str) -> Chain:
        """The configured chain ``name`` (``arm_left``, ``arm_right``, ...)."""
        if name not in self.config.chains:
            raise RobotError(f"unknown chain {name!r} (chains: {', '.join(self.chain_names)})")
        if name not in self._chains:
            c = self.config.chains[name]
            self._chains[name] = Chain(self.description, c.base, c.tip, name)
        return self._chains[name]

    def chain_indices(self, name: str) -> NDArray[np.intp]:
        """Positions of a chain's joints in the full joint vector."""
        return np.array([self._index[n] for n in self.chain(name).joint_names])

    def joint_index(self, name: str) -> int:
        """Position of joint ``name`` in the full joint vector."""
        try:
            return self._index[name]
        except KeyError:
            raise RobotError(f"unknown joint {name!r}") from None

    def check_q(self, q: ArrayLike) -> Array:
        """Full joint vector as floats; raises :class:`RobotError` if wrong length or not finite."""
        arr = np.asarray(q, dtype=float).reshape(-1)
        if arr.shape[0] != self.n:
            raise RobotError(f"robot {self.name}: expected {self.n} joint values, got "
                             f"{arr.shape[0]}")
        if not np.all(np.isfinite(arr)):
            raise RobotError(f"robot {self.name}: joint values must be finite")
        return arr

    def q_from_mapping(self, values: Mapping[str, float]) -> Array:
        """Full joint vector from a name → value mapping; every joint must be present."""
        missing = [n for n in self.joint_names if n not in values]
        if missing:
            raise RobotError(f"missing joint values: {', '.join(missing)}")
        return np.array([float(values[n]) for n in self.joint_names])

    # ------------------------------------------------------------------ tree FK
    @property
    def tree_links(self) -> tuple[str, ...]:
        """The links in the order of :meth:`link_pose_array`."""
        return self._tree_links

    def link_pose_array(self, q: ArrayLike) -> Array:
        """Pose (4×4, root frame) of every link of :attr:`tree_links`, (L, 4, 4),
        (2.9)-(2.11) over the tree."""
        q = np.ascontiguousarray(self.check_q(q))
        try:
            return kernels.tree_poses(*self._tree, q, len(self._tree_links))
        except ValueError:
            raise RobotError(f"robot {self.name}: joint values must be finite") from None

    def link_poses(self, q: ArrayLike) -> dict[str, Array]:
        """Pose (4×4, root frame) of every link, (2.9)-(2.11) over the tree."""
        return dict(zip(self._tree_links, self.link_pose_array(q), strict=True))

    def segments(self, q: ArrayLike, table: Mapping[str, Segment] | None = None,
                 poses: Mapping[str, Array] | None = None) -> Segments:
        """Bounding segments at ``q``: from ``offset`` in ``link``'s frame to
        ``end_offset`` in ``end``'s frame (by default the two frame origins)."""
        table = table if table is not None else self.config.segments
        if poses is None:
            poses = self.link_poses(q)
        ends = np.empty((len(table), 2, 3))
        for k, (name, seg) in enumerate(table.items()):
            for end, (link, point) in enumerate(((seg.link, seg.offset),
                                                 (seg.end, seg.end_offset))):
                if link not in poses:
                    raise RobotError(f"robot.segments.{name}: unknown link {link!r}")
                T = poses[link]
                ends[k, end] = T[:3, :3] @ np.asarray(point, dtype=float) + T[:3, 3]
        return Segments(tuple(table), tuple(s.link for s in table.values()), ends,
                        np.array([s.radius for s in table.values()]))


def load_robot(config: RobotConfig | None = None) -> RobotModel:
    """The robot of ``config`` (default: the bundled DIA10 stand-in)."""
    config = config if config is not None else RobotConfig()
    path = config.urdf or URDF_PATH
    return RobotModel(load_urdf(path), config)
