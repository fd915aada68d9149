"""Out-of-reach points (§4.3.3): the workspace ball, then the enlarged shapes.

"First the points outside the robot's workspace are removed; then the shapes that
removed the robot are reused with larger dimensions, and the points outside them are
removed." The workspace is a ball around a point c on the waist axis whose radius
bounds, over every configuration, how far any bounding shape reaches from c
(triangle inequality along the kinematic tree; distances to c are invariant under
rotations about axes through c).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hri_tools.config import Segment
from hri_tools.robot import RobotModel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Workspace:
    """A ball: points with ‖p − c‖² < R² are inside."""

    centre: Array
    radius: float

    def contains(self, points: Array) -> NDArray[np.bool_]:
        """Inside test per point (N, 3)."""
        c = self.centre
        dx = points[:, 0] - c[0]
        dy = points[:, 1] - c[1]
        dz = points[:, 2] - c[2]
        return dx * dx + dy * dy + dz * dz < self.radius * self.radius


def _through(point: Array, direction: Array, c: Array) -> bool:
    return bool(np.linalg.norm(np.cross(c - point, direction)) < 1e-9)


def waist_centre(model: RobotModel, table: Mapping[str, Segment]) -> Array:
    """A point on the first revolute axis from the root (the waist), at the height of
    the mean segment endpoint at q = 0; the mean endpoint if there is no such axis."""
    poses = model.link_poses(np.zeros(model.n))
    pts = np.array([poses[s.link][:3, 3] for s in table.values()]
                   + [poses[s.end][:3, 3] for s in table.values()])
    mean = pts.mean(axis=0)
    for j in model.description.joints:
        if j.parent == model.root and j.type in ("revolute", "continuous"):
            o = poses[j.child][:3, 3]
            h = poses[j.child][:3, :3] @ j.axis
            return o + float((mean - o) @ h) * h
    return mean


def reach_bounds(model: RobotModel, centre: Array) -> dict[str, float]:
    """Upper bound, over all configurations, of ‖origin of link − c‖ for every link
    (prismatic joints add their travel, max(|lower|, |upper|) m)."""
    poses = model.link_poses(np.zeros(model.n))
    bound = {model.root: float(np.linalg.norm(poses[model.root][:3, 3] - centre))}
    exact = {model.root: True}
    children: dict[str, list] = {}
    for j in model.description.joints:
        children.setdefault(j.parent, []).append(j)
    queue = [model.root]
    while queue:
        parent = queue.pop(0)
        for j in children.get(parent, []):
            p0 = poses[j.child][:3, 3]
            # a prismatic joint moves the child's origin up to max(|lower|, |upper|)
            travel = max(abs(j.lower), abs(j.upper)) if j.type == "prismatic" else 0.0
            if exact[parent]:
                bound[j.child] = float(np.linalg.norm(p0 - centre)) + travel
            else:
                bound[j.child] = (bound[parent] + float(np.linalg.norm(j.origin[:3, 3]))
                                  + travel)
            if j.type == "fixed":
                exact[j.child] = exact[parent]
            elif j.type in ("revolute", "continuous"):
                h = poses[j.child][:3, :3] @ j.axis
                exact[j.child] = exact[parent] and _through(p0, h, centre)
            else:
                exact[j.child] = False
            queue.append(j.child)
    return bound


def workspace_ball(model: RobotModel, table: Mapping[str, Segment], extent: Array) -> Workspace:
    """The ball that holds every shape at every configuration; ``extent[k]`` is how far
    segment k's shapes reach from the segment."""
    c = waist_centre(model, table)
    b = reach_bounds(model, c)
    r = max(max(b[s.link] + float(np.linalg.norm(s.offset)),
                b[s.end] + float(np.linalg.norm(s.end_offset))) + float(e)
            for s, e in zip(table.values(), extent, strict=True))
    return Workspace(c, float(r))


def crop_floor(labels: NDArray[np.uint16], points: Array, min_height: float) -> None:
    """Kept points lower than ``min_height`` (the floor, static background) become
    out of reach, in place; ``min_height`` ≤ 0 changes nothing."""
    if min_height > 0.0:
        from hri_tools.filtering import labels as lab

        labels[(labels == lab.KEPT) & (points[..., 2] < min_height)] = lab.OUT_OF_REACH
