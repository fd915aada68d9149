"""The operator's part placement, compiled (:mod:`hri_tools.sim.operator` documents the
model; its ``Operator.body_poses`` evaluates the path and calls :func:`place_parts`).

The arithmetic is CPython's, operation for operation: the same libm calls (``sin``,
``cos``, ``acos``, ``pow``), no reassociation, no fused multiply-add, so the poses
are bit for bit those of the scalar Python code it replaced (tested). A power
``x ** e`` takes its exponent as an argument (``half`` = 0.5, ``two`` = 2.0, given at
run time): with a constant exponent the compiler turns ``pow(x, 0.5)`` into ``sqrt``,
which rounds differently from libm's ``pow`` for about 0.1% of the arguments.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def arm(sx: float, sy: float, sz: float, gx: float, gy: float, gz: float, l1: float,
        l2: float, two: float, out: np.ndarray) -> None:
    """Elbow and hand (``out`` (6): elbow then hand, m, base frame) of an arm from the
    shoulder ``s`` (m) with segments ``l1``, ``l2`` (m) reaching for ``g`` (m): straight
    toward it when out of reach, else bent with the elbow down (``two`` = 2.0)."""
    vx, vy, vz = gx - sx, gy - sy, gz - sz
    d = math.sqrt(vx * vx + vy * vy + vz * vz)
    if d < 1e-9:
        vx, vy, vz, d = 0.0, 0.0, -1.0, 1e-9
    ux, uy, uz = vx / d, vy / d, vz / d
    if d >= l1 + l2 - 1e-9:
        ex, ey, ez = sx + l1 * ux, sy + l1 * uy, sz + l1 * uz
        out[0], out[1], out[2] = ex, ey, ez
        out[3], out[4], out[5] = ex + l2 * ux, ey + l2 * uy, ez + l2 * uz
        return
    d = max(d, abs(l1 - l2) + 1e-6)
    # w: straight down, less its part along u
    k = 0.0 * ux + 0.0 * uy + -1.0 * uz
    wx, wy, wz = 0.0 - k * ux, 0.0 - k * uy, -1.0 - k * uz
    if math.sqrt(wx * wx + wy * wy + wz * wz) < 1e-9:  # u vertical: u × x̂
        wx, wy, wz = uy * 0.0 - uz * 0.0, uz * 1.0 - ux * 0.0, ux * 0.0 - uy * 1.0
    n = math.sqrt(wx * wx + wy * wy + wz * wz)
    wx, wy, wz = wx / n, wy / n, wz / n
    cos_a = (l1 ** two + d ** two - l2 ** two) / (2 * l1 * d)
    a = math.acos(min(max(cos_a, -1.0), 1.0))
    ca, sa = math.cos(a), math.sin(a)
    out[0] = sx + l1 * (ca * ux + sa * wx)
    out[1] = sy + l1 * (ca * uy + sa * wy)
    out[2] = sz + l1 * (ca * uz + sa * wz)
    out[3], out[4], out[5] = sx + d * ux, sy + d * uy, sz + d * uz


@njit(cache=True)
def _limb(a: np.ndarray, b: np.ndarray, half: float, out: np.ndarray) -> None:
    """A capsule from ``a`` to ``b`` (3 each, m): its centre and the pybullet (x, y, z,
    w) quaternion turning +z onto a → b, into ``out`` (7)."""
    ax, ay, az = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    n = math.sqrt(ax * ax + ay * ay + az * az)
    out[0] = (a[0] + b[0]) / 2
    out[1] = (a[1] + b[1]) / 2
    out[2] = (a[2] + b[2]) / 2
    x, y, z = ax / n, ay / n, az / n
    if z < -1 + 1e-12:
        out[3], out[4], out[5], out[6] = 1.0, 0.0, 0.0, 0.0
        return
    # half-angle form: q = (1 + z, ẑ × d) normalised, ẑ × d = (−y, x, 0)
    w = 1.0 + z
    m = (w * w + x * x + y * y) ** half
    out[3], out[4], out[5], out[6] = -y / m, x / m, 0.0, w / m


@njit(cache=True)
def place_parts(gx: float, gy: float, gz: float, c: float, sn: float, speed: float,
                t: float, s: float, reach: float, target: np.ndarray, reach_left: bool,
                q_body: np.ndarray, lengths: np.ndarray, period: float, half: float,
                two: float, out: np.ndarray) -> None:
    """Every part's pose (``out`` (11, 7): position (m, base frame) and pybullet
    (x, y, z, w) quaternion, in ``Operator.parts`` order) of an operator whose ground
    point is ``g`` (m), heading ``(c, −sn; sn, c)`` about z (orientation ``q_body``,
    (x, y, z, w)), walking at ``speed`` (m/s) at time ``t`` (s), scaled by ``s``
    (height / 1.75 m), the reaching arm (the left one when ``reach_left``) ``reach``
    (0 … 1) of the way to ``target`` (3, m). ``lengths`` (4, m at 1.75 m): upper arm,
    forearm, thigh, shin; ``period`` the gait's (s); ``half`` = 0.5, ``two`` = 2.0."""
    swing = 0.4 * min(speed / 1.2, 1.0) * math.sin(2 * math.pi * t / period)
    for row in (0, 1, 10):
        z = (1.21 if row == 0 else 1.64 if row == 1 else 0.92) * s
        out[row, 0] = gx + c * 0.0 - sn * 0.0
        out[row, 1] = gy + sn * 0.0 + c * 0.0
        out[row, 2] = gz + z
        out[row, 3:] = q_body
    l1, l2 = lengths[0] * s, lengths[1] * s
    ends = np.empty((4, 2, 3))  # per limb of a side: from, to
    elbow_hand = np.empty(6)
    for side in range(2):  # left (+y), right (−y)
        sign = 1.0 if side == 0 else -1.0
        y = sign * 0.245 * s
        sx, sy, sz = gx + c * 0.0 - sn * y, gy + sn * 0.0 + c * y, gz + 1.44 * s
        phase = swing if side == 0 else -swing
        sin_p, cos_p = math.sin(phase), math.cos(phase)
        length, hx, hz = l1 + l2, math.sin(-phase), -cos_p
        hand_x = sx + length * (c * hx)
        hand_y = sy + length * (sn * hx)
        hand_z = sz + length * hz
        if (side == 0) == reach_left:
            r = reach
            hand_x = (1 - r) * hand_x + r * target[0]
            hand_y = (1 - r) * hand_y + r * target[1]
            hand_z = (1 - r) * hand_z + r * target[2]
        arm(sx, sy, sz, hand_x, hand_y, hand_z, l1, l2, two, elbow_hand)
        ends[0, 0, 0], ends[0, 0, 1], ends[0, 0, 2] = sx, sy, sz
        ends[0, 1] = elbow_hand[:3]
        ends[1, 0] = elbow_hand[:3]
        ends[1, 1] = elbow_hand[3:]
        y = sign * 0.1 * s
        px, py, pz = gx + c * 0.0 - sn * y, gy + sn * 0.0 + c * y, gz + 0.92 * s
        length = lengths[2] * s
        kx = px + length * (c * sin_p)
        ky = py + length * (sn * sin_p)
        kz = pz + length * -cos_p
        ends[2, 0, 0], ends[2, 0, 1], ends[2, 0, 2] = px, py, pz
        ends[2, 1, 0], ends[2, 1, 1], ends[2, 1, 2] = kx, ky, kz
        length, fx, fz = lengths[3] * s, math.sin(0.5 * phase), -math.cos(0.5 * phase)
        ends[3, 0, 0], ends[3, 0, 1], ends[3, 0, 2] = kx, ky, kz
        ends[3, 1, 0] = kx + length * (c * fx)
        ends[3, 1, 1] = ky + length * (sn * fx)
        ends[3, 1, 2] = kz + length * fz
        for limb in range(4):
            _limb(ends[limb, 0], ends[limb, 1], half, out[2 + 4 * side + limb])
