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
from hri_tools.sim.obstacles import make_body
from hri_tools.sim.paths import Path, path_from_dict

Array = NDArray[np.float64]

GAIT_PERIOD = 1.1  # s
SKIN = [0.87, 0.68, 0.55, 1.0]
SHIRT = [0.2, 0.55, 0.35, 1.0]
TROUSERS = [0.2, 0.22, 0.3, 1.0]
LIMBS = {"upper_arm": (0.30, 0.05, SHIRT), "forearm": (0.27, 0.045, SKIN),
         "thigh": (0.45, 0.07, TROUSERS), "shin": (0.45, 0.055, TROUSERS)}  # length, radius (m)


@dataclass(frozen=True)
class Part:
    """One primitive: ``shape`` with ``size`` and colour; a capsule spans ``a`` → ``b``."""

    name: str
    shape: str
    size: dict[str, float]
    rgba: list[float]


def _quat_z_to(d: Array) -> list[float]:
    """pybullet quaternion (x, y, z, w) turning +z onto unit vector ``d``."""
    x, y, z = float(d[0]), float(d[1]), float(d[2])
    if z < -1 + 1e-12:
        return [1.0, 0.0, 0.0, 0.0]
    # half-angle form: q = (1 + z, ẑ × d) normalised, ẑ × d = (−y, x, 0)
    w = 1.0 + z
    n = (w * w + x * x + y * y) ** 0.5
    return [-y / n, x / n, 0.0, w / n]


def two_link_arm(shoulder: Array, goal: Array, l1: float, l2: float) -> tuple[Array, Array]:
    """Elbow and hand of an arm (segments ``l1``, ``l2``) reaching for ``goal``:
    straight toward it when out of reach, else bent with the elbow down."""
    v = goal - shoulder
    d = float(np.linalg.norm(v))
    if d < 1e-9:
        v, d = np.array([0.0, 0.0, -1.0]), 1e-9
    u = v / d
    if d >= l1 + l2 - 1e-9:
        elbow = shoulder + l1 * u
        return elbow, elbow + l2 * u
    d = max(d, abs(l1 - l2) + 1e-6)
    down = np.array([0.0, 0.0, -1.0])
    w = down - np.dot(down, u) * u
    if np.linalg.norm(w) < 1e-9:
        w = np.cross(u, [1.0, 0.0, 0.0])
    w /= np.linalg.norm(w)
    cos_a = (l1**2 + d**2 - l2**2) / (2 * l1 * d)
    a = float(np.arccos(np.clip(cos_a, -1.0, 1.0)))
    elbow = shoulder + l1 * (np.cos(a) * u + np.sin(a) * w)
    return elbow, shoulder + d * u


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
        heading = float(np.arctan2(d[1], d[0])) if np.linalg.norm(d) > 1e-9 else 0.0
        v = self.path.velocity(t)
        return g, rot_z(heading), float(np.linalg.norm(v[:2]))

    def reach(self, t: float) -> float:
        """Reach fraction at ``t`` (0 arm down … 1 pointing at the target)."""
        return float(np.clip(np.interp(t, self.reach_times, self.reach_values), 0.0, 1.0))

    def placements(self, t: float) -> list[tuple[Array, list[float]]]:
        """(position, pybullet quaternion) of every part at ``t``, in :meth:`parts` order."""
        s = self._s
        g, R, speed = self._frame(t)
        swing = 0.4 * min(speed / 1.2, 1.0) * np.sin(2 * np.pi * t / GAIT_PERIOD)

        def world(p_local: Array) -> Array:
            return g + R @ p_local

        qR = quat.from_matrix(R)
        q_body = [float(qR[1]), float(qR[2]), float(qR[3]), float(qR[0])]
        out: list[tuple[Array, list[float]]] = [
            (world(np.array([0.0, 0.0, 1.21 * s])), q_body),
            (world(np.array([0.0, 0.0, 1.64 * s])), q_body)]
        limbs: dict[str, tuple[Array, Array]] = {}
        for side, sign in (("left", 1.0), ("right", -1.0)):
            shoulder = world(np.array([0.0, sign * 0.245 * s, 1.44 * s]))
            phase = swing if side == "left" else -swing
            hang = R @ np.array([np.sin(-phase), 0.0, -np.cos(phase)])
            l1, l2 = LIMBS["upper_arm"][0] * s, LIMBS["forearm"][0] * s
            hand = shoulder + (l1 + l2) * hang
            if side == self.arm:
                r = self.reach(t)
                hand = (1 - r) * hand + r * self.reach_target
            elbow, hand = two_link_arm(shoulder, hand, l1, l2)
            limbs[f"{side}_upper_arm"] = (shoulder, elbow)
            limbs[f"{side}_forearm"] = (elbow, hand)
            hip = world(np.array([0.0, sign * 0.1 * s, 0.92 * s]))
            thigh = R @ np.array([np.sin(phase), 0.0, -np.cos(phase)])
            shin = R @ np.array([np.sin(0.5 * phase), 0.0, -np.cos(0.5 * phase)])
            knee = hip + LIMBS["thigh"][0] * s * thigh
            limbs[f"{side}_thigh"] = (hip, knee)
            limbs[f"{side}_shin"] = (knee, knee + LIMBS["shin"][0] * s * shin)
        for part in self.parts()[2:-1]:
            a, b = limbs[part.name]
            axis = b - a
            out.append(((a + b) / 2, _quat_z_to(axis / np.linalg.norm(axis))))
        out.append((world(np.array([0.0, 0.0, 0.92 * s])), q_body))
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
        if self._bullet is None:
            raise ScenarioError(f"operator {self.name}: update() before build()")
        for body, (pos, q) in zip(self.bodies, self.placements(t), strict=True):
            self._bullet.call("resetBasePositionAndOrientation", body, pos.tolist(), q)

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
