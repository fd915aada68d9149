"""A human operator built from primitives: torso (box), head (sphere), arms and
legs (capsules), moved along scripted, time-parametrised paths.

The operator's ground point follows ``path`` (z ignored), always facing the
horizontal point ``face``. Legs and the free arm swing while walking (amplitude
growing with walking speed, 1.1 s gait period). One arm (``arm``: the
operator's own ``left`` or ``right``) reaches: its hand moves from hanging down
to ``reach_target`` by the reach fraction (0 … 1, keyframed in time), the elbow
bending (down) when the target is nearer than the arm's length. Sizes scale
with ``height`` (1.75 m: torso 0.38 m wide, 0.22 m deep, 0.58 m tall; arms
0.57 m; legs 0.90 m).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.geometry import quaternion as quat
from hri_tools.geometry.transforms import rot_z
from hri_tools.sim._bullet import Bullet
from hri_tools.sim._fields import mapping, num, string, vec
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.obstacles import make_body, move_bodies
from hri_tools.sim.paths import Path, path_from_dict

Array = NDArray[np.float64]

GAIT_PERIOD = 1.1  # s
SKIN = [0.87, 0.68, 0.55, 1.0]
SHIRT = [0.2, 0.55, 0.35, 1.0]
TROUSERS = [0.2, 0.22, 0.3, 1.0]
LIMBS = {"upper_arm": (0.30, 0.05, SHIRT), "forearm": (0.27, 0.045, SKIN),
         "thigh": (0.45, 0.07, TROUSERS), "shin": (0.45, 0.055, TROUSERS)}  # length, radius (m)
#: the limb capsules, in :meth:`Operator.parts` order
LIMB_NAMES = tuple(f"{side}_{limb}" for side in ("left", "right") for limb in LIMBS)
_LENGTHS = np.array([LIMBS[n][0] for n in ("upper_arm", "forearm", "thigh", "shin")])
_XYZW = np.array([1, 2, 3, 0])  # (w, x, y, z) → pybullet's (x, y, z, w)


def _norm(v: Array) -> float:
    """‖v‖ as ``np.linalg.norm`` computes it (to the bit), without its overhead."""
    return float(np.sqrt(v.dot(v)))


@dataclass(frozen=True)
class Part:
    """One primitive: ``shape`` with ``size`` and colour; a capsule spans ``a`` → ``b``."""

    name: str
    shape: str
    size: dict[str, float]
    rgba: list[float]


def two_link_arm(shoulder: Array, goal: Array, l1: float, l2: float) -> tuple[Array, Array]:
    """Elbow and hand (3 each, m) of an arm from ``shoulder`` (3, m, base frame) with
    segments ``l1``, ``l2`` (m) reaching for ``goal`` (3, m): straight toward it when
    out of reach, else bent with the elbow down
    (:func:`hri_tools.sim.operator_kernels.arm`)."""
    from hri_tools.sim.operator_kernels import arm

    out = np.empty(6)
    arm(float(shoulder[0]), float(shoulder[1]), float(shoulder[2]), float(goal[0]),
        float(goal[1]), float(goal[2]), float(l1), float(l2), 2.0, out)
    return out[:3].copy(), out[3:].copy()


@dataclass
class Operator:
    """A walking, reaching human made of 11 primitives; one obstacle."""

    name: str
    path: Path
    face: Array
    reach_times: Array = field(default_factory=lambda: np.array([0.0]))
    reach_values: Array = field(default_factory=lambda: np.array([0.0]))
    reach_target: Array = field(default_factory=lambda: np.array([0.8, 0.65, 1.3]))
    arm: str = "right"
    height: float = 1.75
    bodies: list[int] = field(default_factory=list)
    _bullet: Bullet | None = field(default=None, repr=False)

    # ------------------------------------------------------------------ geometry
    @property
    def _s(self) -> float:
        return self.height / 1.75

    def parts(self) -> list[Part]:
        """The primitives, in a fixed order; a limb capsule is ``L − r`` long
        between cap centres, so it overlaps its joints by ``r/2``."""
        s = self._s
        ps = [Part("torso", "box", {"halfExtents": [0.11 * s, 0.19 * s, 0.29 * s]}, SHIRT),
              Part("head", "sphere", {"radius": 0.11 * s}, SKIN)]
        for side in ("left", "right"):
            for limb, (length, radius, rgba) in LIMBS.items():
                ps.append(Part(f"{side}_{limb}", "capsule",
                               {"radius": radius * s, "length": (length - radius) * s}, rgba))
        ps.append(Part("pelvis", "box", {"halfExtents": [0.1 * s, 0.17 * s, 0.07 * s]}, TROUSERS))
        return ps

    def _frame(self, t: float) -> tuple[Array, Array, float]:
        """Ground position, heading rotation and walking speed at ``t``."""
        g = self.path.position(t)
        g[2] = 0.0
        d = self.face[:2] - g[:2]
        heading = float(np.arctan2(d[1], d[0])) if _norm(d) > 1e-9 else 0.0
        v = self.path.velocity(t)
        return g, rot_z(heading), _norm(v[:2])

    def reach(self, t: float) -> float:
        """Reach fraction at ``t`` (0 arm down … 1 pointing at the target)."""
        return min(max(float(np.interp(t, self.reach_times, self.reach_values)), 0.0), 1.0)

    def placements(self, t: float) -> list[tuple[Array, list[float]]]:
        """(position, pybullet quaternion) of every part at ``t``, in :meth:`parts` order
        (:meth:`body_poses`'s rows)."""
        return [(row[:3].copy(), row[3:].tolist()) for row in self.body_poses(t)]

    def body_poses(self, t: float, out: Array | None = None) -> Array:
        """Every part's pose at ``t`` as :meth:`update` sets it in pybullet: (11, 7) in
        :meth:`parts` order (into ``out`` if given), the position (m, base frame) and
        the (x, y, z, w) quaternion. The path and the heading here, the placement
        compiled (:func:`hri_tools.sim.operator_kernels.place_parts`: a ground-truth
        query places the operator 20 times per simulated second)."""
        from hri_tools.sim.operator_kernels import place_parts

        g, R, speed = self._frame(t)
        qR = quat.from_matrix(R)
        out = np.empty((11, 7)) if out is None else out
        place_parts(float(g[0]), float(g[1]), float(g[2]), float(R[0, 0]), float(R[1, 0]),
                    speed, t, self._s, self.reach(t),
                    np.ascontiguousarray(self.reach_target, dtype=float), self.arm == "left",
                    qR[_XYZW], _LENGTHS, GAIT_PERIOD, 0.5, 2.0, out)
        return out

    # ------------------------------------------------------------------ pybullet
    def build(self, bullet: Bullet) -> list[int]:
        """Create one pybullet body per part; returns their ids."""
        self._bullet = bullet
        self.bodies = []
        for part, (pos, _) in zip(self.parts(), self.placements(0.0), strict=True):
            self.bodies.append(make_body(bullet, part.shape, part.size, part.rgba, pos))
        self.update(0.0)
        return self.bodies

    def update(self, t: float) -> None:
        """Move every part to its place at time ``t``."""
        self.move(self.body_poses(t))

    def move(self, poses: Array) -> None:
        """Put every part at ``poses`` (11, 7; as :meth:`body_poses` gives them) in
        pybullet."""
        if self._bullet is None:
            raise ScenarioError(f"operator {self.name}: update() before build()")
        move_bodies(self._bullet, self.bodies, poses)

    def pose(self, t: float) -> Array:
        """Ground-truth pose (4×4): torso centre, x forward, z up."""
        g, R, _ = self._frame(t)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = g + np.array([0.0, 0.0, 1.21 * self._s])
        return T


def operator_from_dict(d: Any, where: str) -> Operator:
    """``{name, kind: operator, path, face, reach: {times, values}, reach_target, arm, height}``."""
    d = mapping(d, where, {"name", "kind", "path", "face", "reach", "reach_target", "arm",
                           "height"}, {"name", "path"})
    op = Operator(string(d["name"], f"{where}.name"), path_from_dict(d["path"], f"{where}.path"),
                  vec(d.get("face", [0.8, 0.65]), f"{where}.face", 2))
    if "reach" in d:
        r = mapping(d["reach"], f"{where}.reach", {"times", "values"}, {"times", "values"})
        times, values = r["times"], r["values"]
        if not isinstance(times, list) or not isinstance(values, list) or \
                len(times) != len(values) or not times:
            raise ScenarioError(f"{where}.reach: 'times' and 'values' must be lists of one length")
        op.reach_times = np.array([num(v, f"{where}.reach.times[{i}]") for i, v in
                                   enumerate(times)])
        if np.any(np.diff(op.reach_times) <= 0):
            raise ScenarioError(f"{where}.reach.times: must be strictly increasing")
        op.reach_values = np.array([num(v, f"{where}.reach.values[{i}]") for i, v in
                                    enumerate(values)])
    if "reach_target" in d:
        op.reach_target = vec(d["reach_target"], f"{where}.reach_target")
    op.arm = string(d.get("arm", "right"), f"{where}.arm", ("left", "right"))
    op.height = num(d.get("height", 1.75), f"{where}.height", positive=True)
    return op
