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

import math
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
#: the limb capsules, in :meth:`Operator.parts` order
LIMB_NAMES = tuple(f"{side}_{limb}" for side in ("left", "right") for limb in LIMBS)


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


def _quat_z_to(d: Array | tuple[float, float, float]) -> list[float]:
    """pybullet quaternion (x, y, z, w) turning +z onto unit vector ``d``."""
    x, y, z = float(d[0]), float(d[1]), float(d[2])
    if z < -1 + 1e-12:
        return [1.0, 0.0, 0.0, 0.0]
    # half-angle form: q = (1 + z, ẑ × d) normalised, ẑ × d = (−y, x, 0)
    w = 1.0 + z
    n = (w * w + x * x + y * y) ** 0.5
    return [-y / n, x / n, 0.0, w / n]


Vec = tuple[float, float, float]


def two_link_arm(shoulder: Array, goal: Array, l1: float, l2: float) -> tuple[Array, Array]:
    """Elbow and hand of an arm (segments ``l1``, ``l2``) reaching for ``goal``:
    straight toward it when out of reach, else bent with the elbow down."""
    elbow, hand = _arm((float(shoulder[0]), float(shoulder[1]), float(shoulder[2])),
                       (float(goal[0]), float(goal[1]), float(goal[2])), l1, l2)
    return np.array(elbow), np.array(hand)


def _arm(shoulder: Vec, goal: Vec, l1: float, l2: float) -> tuple[Vec, Vec]:
    """:func:`two_link_arm` in scalar arithmetic (points in m, base frame)."""
    sx, sy, sz = shoulder
    vx, vy, vz = goal[0] - sx, goal[1] - sy, goal[2] - sz
    d = math.sqrt(vx * vx + vy * vy + vz * vz)
    if d < 1e-9:
        vx, vy, vz, d = 0.0, 0.0, -1.0, 1e-9
    ux, uy, uz = vx / d, vy / d, vz / d
    if d >= l1 + l2 - 1e-9:
        elbow = (sx + l1 * ux, sy + l1 * uy, sz + l1 * uz)
        return elbow, (elbow[0] + l2 * ux, elbow[1] + l2 * uy, elbow[2] + l2 * uz)
    d = max(d, abs(l1 - l2) + 1e-6)
    # w: straight down, less its part along u
    k = 0.0 * ux + 0.0 * uy + -1.0 * uz
    wx, wy, wz = 0.0 - k * ux, 0.0 - k * uy, -1.0 - k * uz
    if math.sqrt(wx * wx + wy * wy + wz * wz) < 1e-9:  # u vertical: u × x̂
        wx, wy, wz = uy * 0.0 - uz * 0.0, uz * 1.0 - ux * 0.0, ux * 0.0 - uy * 1.0
    n = math.sqrt(wx * wx + wy * wy + wz * wz)
    wx, wy, wz = wx / n, wy / n, wz / n
    cos_a = (l1**2 + d**2 - l2**2) / (2 * l1 * d)
    a = math.acos(min(max(cos_a, -1.0), 1.0))
    ca, sa = math.cos(a), math.sin(a)
    elbow = (sx + l1 * (ca * ux + sa * wx), sy + l1 * (ca * uy + sa * wy),
             sz + l1 * (ca * uz + sa * wz))
    return elbow, (sx + d * ux, sy + d * uy, sz + d * uz)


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
        """(position, pybullet quaternion) of every part at ``t``, in :meth:`parts` order.

        Scalar arithmetic (a ground-truth query moves the operator 20 times per
        simulated second): the heading is a rotation about z, ``(c, −s; s, c)``."""
        s = self._s
        g, R, speed = self._frame(t)
        gx, gy, gz = float(g[0]), float(g[1]), float(g[2])
        c, sn = float(R[0, 0]), float(R[1, 0])
        swing = 0.4 * min(speed / 1.2, 1.0) * math.sin(2 * math.pi * t / GAIT_PERIOD)

        def world(x: float, y: float, z: float) -> Vec:
            return (gx + c * x - sn * y, gy + sn * x + c * y, gz + z)

        def along(p: Vec, length: float, x: float, z: float) -> Vec:  # p + length R (x, 0, z)
            return (p[0] + length * (c * x), p[1] + length * (sn * x), p[2] + length * z)

        qR = quat.from_matrix(R)
        q_body = [float(qR[1]), float(qR[2]), float(qR[3]), float(qR[0])]
        out: list[tuple[Array, list[float]]] = [(np.array(world(0.0, 0.0, 1.21 * s)), q_body),
                                                (np.array(world(0.0, 0.0, 1.64 * s)), q_body)]
        limbs: dict[str, tuple[Vec, Vec]] = {}
        l1, l2 = LIMBS["upper_arm"][0] * s, LIMBS["forearm"][0] * s
        target = (float(self.reach_target[0]), float(self.reach_target[1]),
                  float(self.reach_target[2]))
        for side, sign in (("left", 1.0), ("right", -1.0)):
            shoulder = world(0.0, sign * 0.245 * s, 1.44 * s)
            phase = swing if side == "left" else -swing
            sin_p, cos_p = math.sin(phase), math.cos(phase)
            hand = along(shoulder, l1 + l2, math.sin(-phase), -cos_p)
            if side == self.arm:
                r = self.reach(t)
                hand = ((1 - r) * hand[0] + r * target[0], (1 - r) * hand[1] + r * target[1],
                        (1 - r) * hand[2] + r * target[2])
            elbow, hand = _arm(shoulder, hand, l1, l2)
            limbs[f"{side}_upper_arm"] = (shoulder, elbow)
            limbs[f"{side}_forearm"] = (elbow, hand)
            hip = world(0.0, sign * 0.1 * s, 0.92 * s)
            knee = along(hip, LIMBS["thigh"][0] * s, sin_p, -cos_p)
            limbs[f"{side}_thigh"] = (hip, knee)
            limbs[f"{side}_shin"] = (knee, along(knee, LIMBS["shin"][0] * s,
                                                 math.sin(0.5 * phase), -math.cos(0.5 * phase)))
        for name in LIMB_NAMES:
            a, b = limbs[name]
            ax, ay, az = b[0] - a[0], b[1] - a[1], b[2] - a[2]
            n = math.sqrt(ax * ax + ay * ay + az * az)
            out.append((np.array([(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2]),
                        _quat_z_to((ax / n, ay / n, az / n))))
        out.append((np.array(world(0.0, 0.0, 0.92 * s)), q_body))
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
        p, cid = self._bullet.p, self._bullet.cid
        for body, (pos, q) in zip(self.bodies, self.placements(t), strict=True):
            p.resetBasePositionAndOrientation(body, pos.tolist(), q, physicsClientId=cid)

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
