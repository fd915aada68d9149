"""Obstacles: point obstacles (small spheres) on time-parametrised paths, and the
static world (floor, back wall) that the camera sees as background.

Obstacle bodies have mass 0 and collide with nothing (pybullet collision
filter 0): they are moved kinematically each step and never push the robot;
the plant still measures distances to them (:meth:`Plant.closest_distances
<hri_tools.sim.plant.Plant.closest_distances>`, from their collision shapes).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.sim._bullet import Bullet
from hri_tools.sim._fields import num, vec
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.paths import Path, path_from_dict

Array = NDArray[np.float64]


def make_body(bullet: Bullet, shape: str, size: dict[str, Any], rgba: list[float],
              position: Array | None = None, collide: bool = False) -> int:
    """A mass-0 pybullet body of one primitive (visual and collision alike)."""
    p = bullet.p
    geom = {"sphere": p.GEOM_SPHERE, "box": p.GEOM_BOX, "capsule": p.GEOM_CAPSULE,
            "cylinder": p.GEOM_CYLINDER}[shape]
    col_kw = dict(size)
    vis_kw = dict(size)
    if shape in ("capsule", "cylinder"):
        col_kw = {"radius": size["radius"], "height": size["length"]}
        vis_kw = {"radius": size["radius"], "length": size["length"]}
    col = bullet.call("createCollisionShape", geom, **col_kw)
    vis = bullet.call("createVisualShape", geom, rgbaColor=rgba, **vis_kw)
    pos = [0.0, 0.0, -10.0] if position is None else [float(v) for v in position]
    body = bullet.call("createMultiBody", baseMass=0.0, baseCollisionShapeIndex=col,
                       baseVisualShapeIndex=vis, basePosition=pos)
    if not collide:
        bullet.call("setCollisionFilterGroupMask", body, -1, 0, 0)
    return body


def move_bodies(bullet: Bullet, bodies: list[int], poses: Array) -> None:
    """``resetBasePositionAndOrientation`` of each body to its row of ``poses`` (B, 7:
    position (m) and (x, y, z, w) quaternion, base frame)."""
    p, cid = bullet.p, bullet.cid
    for body, row in zip(bodies, poses.tolist(), strict=True):
        p.resetBasePositionAndOrientation(body, row[:3], row[3:], physicsClientId=cid)


@dataclass
class PointObstacle:
    """A sphere of ``radius`` whose centre follows ``path``."""

    name: str
    radius: float
    path: Path
    rgba: list[float] = field(default_factory=lambda: [0.95, 0.75, 0.1, 1.0])
    bodies: list[int] = field(default_factory=list)
    _bullet: Bullet | None = field(default=None, repr=False)

    def build(self, bullet: Bullet) -> list[int]:
        """Create the pybullet body; returns its ids."""
        self._bullet = bullet
        self.bodies = [make_body(bullet, "sphere", {"radius": self.radius}, self.rgba,
                                 self.path.position(0.0))]
        return self.bodies

    def body_poses(self, t: float, out: Array | None = None) -> Array:
        """The body's pose at time ``t`` as :meth:`update` sets it in pybullet: (1, 7)
        (into ``out`` if given), the centre (m, base frame) and the (x, y, z, w)
        quaternion (0, 0, 0, 1)."""
        out = np.empty((1, 7)) if out is None else out
        out[0, :3] = self.path.position(t)
        out[0, 3:] = (0.0, 0.0, 0.0, 1.0)
        return out

    def update(self, t: float) -> None:
        """Move the body to its place at time ``t``."""
        self.move(self.body_poses(t))

    def move(self, poses: Array) -> None:
        """Put the body at ``poses`` (1, 7; as :meth:`body_poses` gives them) in pybullet."""
        if self._bullet is None:
            raise ScenarioError(f"obstacle {self.name}: update() before build()")
        move_bodies(self._bullet, self.bodies, poses)

    def pose(self, t: float) -> Array:
        """Ground-truth pose (4×4, base frame): the centre, identity rotation."""
        T = np.eye(4)
        T[:3, 3] = self.path.position(t)
        return T


def point_obstacle_from_dict(d: Any, where: str) -> PointObstacle:
    """``{name, kind: sphere, radius, path, rgba?}``."""
    if not isinstance(d, dict):
        raise ScenarioError(f"{where}: expected a mapping")
    extra = sorted(set(d) - {"name", "kind", "radius", "path", "rgba"})
    if extra:
        raise ScenarioError(f"{where}.{extra[0]}: unknown key for a sphere obstacle")
    name = d.get("name")
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{where}.name: expected a non-empty string")
    radius = num(d.get("radius", 0.04), f"{where}.radius", positive=True)
    obs = PointObstacle(name, radius, path_from_dict(d.get("path"), f"{where}.path"))
    if "rgba" in d:
        obs.rgba = vec(d["rgba"], f"{where}.rgba", 4).tolist()
    return obs


@dataclass(frozen=True)
class WorldSpec:
    """The static background: a floor (z = 0) and, optionally, a wall behind the
    robot (the plane x = ``wall_x``), both label 0."""

    floor: bool = True
    wall_x: float | None = None
    floor_rgba: tuple[float, ...] = (0.55, 0.52, 0.48, 1.0)
    wall_rgba: tuple[float, ...] = (0.85, 0.85, 0.8, 1.0)

    def build(self, bullet: Bullet) -> list[int]:
        """Create the background bodies; returns their ids."""
        bodies = []
        if self.floor:
            bodies.append(make_body(bullet, "box", {"halfExtents": [6.0, 6.0, 0.01]},
                                    list(self.floor_rgba), np.array([0.0, 0.0, -0.01])))
        if self.wall_x is not None:
            bodies.append(make_body(bullet, "box", {"halfExtents": [0.01, 6.0, 2.0]},
                                    list(self.wall_rgba),
                                    np.array([self.wall_x - 0.01, 0.0, 2.0])))
        return bodies


def world_from_dict(d: Any, where: str = "world") -> WorldSpec:
    """``{floor: bool, wall_x: number | null}``."""
    if d is None:
        return WorldSpec()
    if not isinstance(d, dict):
        raise ScenarioError(f"{where}: expected a mapping")
    extra = sorted(set(d) - {"floor", "wall_x"})
    if extra:
        raise ScenarioError(f"{where}.{extra[0]}: unknown key")
    floor = d.get("floor", True)
    if not isinstance(floor, bool):
        raise ScenarioError(f"{where}.floor: expected true or false")
    wall = d.get("wall_x")
    wall_x = None if wall is None else num(wall, f"{where}.wall_x")
    return WorldSpec(floor, wall_x)
