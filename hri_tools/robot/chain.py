"""A serial kinematic chain: FK of every link frame, point Jacobians (2.27),
manipulability (3.39)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.robot import kernels
from hri_tools.robot.errors import RobotError
from hri_tools.robot.urdf import Joint, RobotDescription

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ChainLink:
    """A link rigid with the chain: it rides on movable joint ``anchor``
    (−1: the chain base) at constant ``offset`` from that joint's child frame."""

    name: str
    anchor: int
    offset: Array


class KernelArrays(NamedTuple):
    """A chain as :mod:`hri_tools.robot.kernels` takes it: ``fixed`` (n, 4, 4), the
    constant transform from the previous movable joint's frame (the base for the
    first) to each movable joint's; ``axes`` (n, 3), each joint's axis in its own
    frame; ``prismatic`` (n,) flags."""

    fixed: Array
    axes: Array
    prismatic: NDArray[np.bool_]


class Chain:
    """Movable joints from ``base`` link to ``tip`` link of a URDF.

    Links rigidly attached (by fixed joints) to any link of the path are part of
    the chain too, so a tool tip or a target can be asked for by name.
    """

    def __init__(self, desc: RobotDescription, base: str, tip: str, name: str = "") -> None:
        self.name = name or f"{base}->{tip}"
        self.base = base
        self.tip = tip
        by_child = {j.child: j for j in desc.joints}
        if base not in desc.links:
            raise RobotError(f"chain {self.name}: unknown base link {base!r}")
        if tip not in desc.links:
            raise RobotError(f"chain {self.name}: unknown tip link {tip!r}")
        path: list[Joint] = []
        link = tip
        while link != base:
            if link not in by_child:
                raise RobotError(f"chain {self.name}: {tip!r} does not descend from {base!r}")
            j = by_child[link]
            path.append(j)
            link = j.parent
        path.reverse()

        fixed: list[Array] = []
        axes: list[Array] = []
        prismatic: list[bool] = []
        joints: list[Joint] = []
        links: dict[str, ChainLink] = {base: ChainLink(base, -1, np.eye(4))}
        acc = np.eye(4)
        anchor = -1
        for j in path:
            if j.movable:
                fixed.append(acc @ j.origin)
                axes.append(j.axis.copy())
                prismatic.append(j.type == "prismatic")
                joints.append(j)
                anchor += 1
                acc = np.eye(4)
            else:
                acc = acc @ j.origin
            links[j.child] = ChainLink(j.child, anchor, acc.copy())
        # links hanging off the path by fixed joints only
        children: dict[str, list[Joint]] = {}
        for j in desc.joints:
            children.setdefault(j.parent, []).append(j)
        stack = list(links)
        while stack:
            parent = stack.pop()
            for j in children.get(parent, []):
                if j.movable or j.child in links:
                    continue
                pl = links[parent]
                links[j.child] = ChainLink(j.child, pl.anchor, pl.offset @ j.origin)
                stack.append(j.child)
        if not joints:
            raise RobotError(f"chain {self.name}: no movable joint between {base!r} and {tip!r}")
        self._fixed = np.ascontiguousarray(np.array(fixed))
        self._axes = np.ascontiguousarray(np.array(axes))
        self._prismatic = np.array(prismatic, dtype=np.bool_)
        self._links = links
        self.joints: tuple[Joint, ...] = tuple(joints)
        self.joint_names: tuple[str, ...] = tuple(j.name for j in joints)
        self.n = len(joints)
        self.lower = np.array([j.lower for j in joints])
        self.upper = np.array([j.upper for j in joints])
        self.velocity = np.array([j.velocity for j in joints])
        self.link_names: tuple[str, ...] = tuple(links)

    @property
    def kernel_arrays(self) -> KernelArrays:
        """The arrays the compiled kinematics take (:class:`KernelArrays`; read only)."""
        return KernelArrays(self._fixed, self._axes, self._prismatic)

    # ------------------------------------------------------------------ inputs
    def check_q(self, q: ArrayLike) -> Array:
        """``q`` as a float array of length n; raises :class:`RobotError` otherwise."""
        if (isinstance(q, np.ndarray) and q.dtype == np.float64 and q.shape == (self.n,)
                and q.flags.c_contiguous):
            return q  # finiteness is checked by the kernels
        arr = np.asarray(q, dtype=float).reshape(-1)
        if arr.shape[0] != self.n:
            raise RobotError(f"chain {self.name}: expected {self.n} joint values, got "
                             f"{arr.shape[0]}")
        if not np.all(np.isfinite(arr)):
            raise RobotError(f"chain {self.name}: joint values must be finite")
        return np.ascontiguousarray(arr)

    def link(self, name: str) -> ChainLink:
        """The chain link called ``name``; raises :class:`RobotError` if unknown."""
        try:
            return self._links[name]
        except KeyError:
            raise RobotError(f"chain {self.name}: unknown link {name!r} (links: "
                             f"{', '.join(self.link_names)})") from None

    # ------------------------------------------------------------------ kinematics
    def frames(self, q: ArrayLike) -> Array:
        """Child frames of the n movable joints in the base frame, (n, 4, 4), (2.9)."""
        try:
            return kernels.chain_frames(self._fixed, self._axes, self._prismatic,
                                        self.check_q(q))
        except ValueError:
            raise RobotError(f"chain {self.name}: joint values must be finite") from None

    def link_pose(self, q: ArrayLike, link: str | None = None,
                  frames: Array | None = None) -> Array:
        """Pose (4×4, base frame) of ``link`` (default: the tip), (2.9)-(2.11)."""
        cl = self.link(link or self.tip)
        if frames is None:
            frames = self.frames(q)
        if cl.anchor < 0:
            return cl.offset.copy()
        return frames[cl.anchor] @ cl.offset

    def link_poses(self, q: ArrayLike) -> dict[str, Array]:
        """Pose of every chain link, by name."""
        frames = self.frames(q)
        return {name: self.link_pose(q, name, frames) for name in self._links}

    def n_active(self, link: str) -> int:
        """How many joints move ``link`` (the Jacobian's non-zero columns)."""
        return self.link(link).anchor + 1

    def jacobian_at(self, q: ArrayLike, link: str, p_base: ArrayLike,
                    frames: Array | None = None) -> Array:
        """6×n geometric Jacobian (2.27) of base-frame point ``p_base`` rigid with ``link``."""
        if frames is None:
            frames = self.frames(q)
        p = np.ascontiguousarray(np.asarray(p_base, dtype=float).reshape(3))
        return kernels.point_jacobian(frames, self._axes, self._prismatic, self.n_active(link), p)

    def jacobian(self, q: ArrayLike, link: str | None = None,
                 point: Sequence[float] | Array | None = None,
                 frames: Array | None = None) -> Array:
        """6×n Jacobian (2.27) of ``point`` (in ``link``'s frame; default its origin)."""
        link = link or self.tip
        if frames is None:
            frames = self.frames(q)
        T = self.link_pose(q, link, frames)
        p = T[:3, 3] if point is None else T[:3, :3] @ np.asarray(point, float) + T[:3, 3]
        return self.jacobian_at(q, link, p, frames)

    def fk_jacobian(self, q: ArrayLike) -> tuple[Array, Array]:
        """Tip pose and tip Jacobian from one compiled FK pass (the controller's hot path)."""
        tip = self._links[self.tip]
        if tip.anchor != self.n - 1:  # the tip rides on an earlier joint: general path
            frames = self.frames(q)
            T = self.link_pose(q, self.tip, frames)
            return T, self.jacobian_at(q, self.tip, T[:3, 3], frames)
        try:
            return kernels.tip_pose_jacobian(self._fixed, self._axes, self._prismatic,
                                             self.check_q(q), tip.offset)
        except ValueError:
            raise RobotError(f"chain {self.name}: joint values must be finite") from None

    def manipulability(self, q: ArrayLike, m: int = 6) -> float:
        """w(θ) = sqrt(det(J Jᵀ)), eq. (3.39), of the tip Jacobian's first m rows
        (m = 3 position only, m = 6 pose)."""
        _, J = self.fk_jacobian(q)
        Jm = J[:3] if m == 3 else J
        return float(np.sqrt(max(np.linalg.det(Jm @ Jm.T), 0.0)))
