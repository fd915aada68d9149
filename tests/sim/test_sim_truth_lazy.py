"""The ground truth without pybullet round trips: the operator placed in compiled
code, the obstacles' poses taken from the obstacles and turned into what pybullet
stores, the least distances without the per-link table. Each checked bit for bit
against the path it replaced (the scalar placement; the poses read back from
pybullet; the least of the full table), over many steps of a moving robot and a
moving operator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_bodies import ball_in_pedestal, block_in_pedestal

from hri_tools.geometry import quaternion as quat
from hri_tools.sim._bullet import Bullet
from hri_tools.sim.obstacles import PointObstacle, make_body
from hri_tools.sim.operator import GAIT_PERIOD, LIMB_NAMES, LIMBS, Operator
from hri_tools.sim.paths import OscillatePath
from hri_tools.sim.scenarios import load_scenario
from hri_tools.sim.scene import Scene
from hri_tools.sim.truth_kernels import stored_poses


# ---------------------------------------------------------------- the scalar reference
def _quat_z_to(x: float, y: float, z: float) -> list[float]:
    """The placement's scalar code before it was compiled (commit af59282)."""
    if z < -1 + 1e-12:
        return [1.0, 0.0, 0.0, 0.0]
    w = 1.0 + z
    n = (w * w + x * x + y * y) ** 0.5
    return [-y / n, x / n, 0.0, w / n]


def _arm(shoulder, goal, l1, l2):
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
    k = 0.0 * ux + 0.0 * uy + -1.0 * uz
    wx, wy, wz = 0.0 - k * ux, 0.0 - k * uy, -1.0 - k * uz
    if math.sqrt(wx * wx + wy * wy + wz * wz) < 1e-9:
        wx, wy, wz = uy * 0.0 - uz * 0.0, uz * 1.0 - ux * 0.0, ux * 0.0 - uy * 1.0
    n = math.sqrt(wx * wx + wy * wy + wz * wz)
    wx, wy, wz = wx / n, wy / n, wz / n
    cos_a = (l1**2 + d**2 - l2**2) / (2 * l1 * d)
    a = math.acos(min(max(cos_a, -1.0), 1.0))
    ca, sa = math.cos(a), math.sin(a)
    elbow = (sx + l1 * (ca * ux + sa * wx), sy + l1 * (ca * uy + sa * wy),
             sz + l1 * (ca * uz + sa * wz))
    return elbow, (sx + d * ux, sy + d * uy, sz + d * uz)


def _scalar_poses(op: Operator, t: float) -> np.ndarray:
    s = op.height / 1.75
    g, R, speed = op._frame(t)
    gx, gy, gz = float(g[0]), float(g[1]), float(g[2])
    c, sn = float(R[0, 0]), float(R[1, 0])
    swing = 0.4 * min(speed / 1.2, 1.0) * math.sin(2 * math.pi * t / GAIT_PERIOD)

    def world(x, y, z):
        return (gx + c * x - sn * y, gy + sn * x + c * y, gz + z)

    def along(p, length, x, z):
        return (p[0] + length * (c * x), p[1] + length * (sn * x), p[2] + length * z)

    qR = quat.from_matrix(R)
    q_body = [float(qR[1]), float(qR[2]), float(qR[3]), float(qR[0])]
    out = [[*world(0.0, 0.0, 1.21 * s), *q_body], [*world(0.0, 0.0, 1.64 * s), *q_body]]
    limbs = {}
    l1, l2 = LIMBS["upper_arm"][0] * s, LIMBS["forearm"][0] * s
    target = [float(v) for v in op.reach_target]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        shoulder = world(0.0, sign * 0.245 * s, 1.44 * s)
        phase = swing if side == "left" else -swing
        sin_p, cos_p = math.sin(phase), math.cos(phase)
        hand = along(shoulder, l1 + l2, math.sin(-phase), -cos_p)
        if side == op.arm:
            r = op.reach(t)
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
        out.append([(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2,
                    *_quat_z_to(ax / n, ay / n, az / n)])
    out.append([*world(0.0, 0.0, 0.92 * s), *q_body])
    return np.array(out)


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=float).view(np.uint64)


@pytest.mark.parametrize("name", ["exp1", "exp2", "exp3"])
def test_compiled_operator_poses_are_the_scalar_code_bit_for_bit(name):
    """Every part of the scenario's operator, both reaching arms, two heights, 1500
    times over the scenario and beyond (the hold at both ends), sign bits included."""
    op = next(o for o in load_scenario(name).build_obstacles() if isinstance(o, Operator))
    for arm, height in (("right", 1.75), ("left", 1.62)):
        op.arm, op.height = arm, height
        for t in np.linspace(-1.0, 70.0, 1500):
            np.testing.assert_array_equal(_bits(op.body_poses(float(t))),
                                          _bits(_scalar_poses(op, float(t))))


def test_stored_poses_are_what_pybullet_returns():
    """Bullet's quaternion → matrix → quaternion, bit for bit against
    getBasePositionAndOrientation: random unit and non-unit quaternions and an
    operator's parts."""
    b = Bullet()
    try:
        body = make_body(b, "box", {"halfExtents": [0.1, 0.1, 0.1]}, [1, 0, 0, 1])
        rng = np.random.default_rng(5)
        q = rng.normal(size=(3000, 4))
        q[:1500] /= np.linalg.norm(q[:1500], axis=1, keepdims=True)
        q[100:110] = [[0, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, -1],
                      [-0.0, -0.0, 0.6, 0.8], [0.0, 0.0, -0.6, 0.8], [0.5, 0.5, 0.5, 0.5],
                      [0.5, -0.5, 0.5, -0.5], [1e-9, 0, 0, 1]]
        op = next(o for o in load_scenario("exp3").build_obstacles()
                  if isinstance(o, Operator))
        poses = np.vstack([np.hstack([rng.uniform(-2, 2, (3000, 3)), q]),
                           *[op.body_poses(t) for t in np.linspace(0, 20, 100)]])
        want = []
        for row in poses.tolist():
            b.call("resetBasePositionAndOrientation", body, row[:3], row[3:])
            pos, orn = b.call("getBasePositionAndOrientation", body)
            want.append([*pos, *orn])
        np.testing.assert_array_equal(_bits(stored_poses(poses)), _bits(np.array(want)))
    finally:
        b.close()


def _moving_scene(name: str) -> Scene:
    """The scenario's obstacles and a sphere swinging through the pedestal (a 0.26 ×
    0.26 × 0.9 m box at the origin): apart, penetrating with its centre outside
    (exact), its centre inside (the core overlaps: pybullet's depth)."""
    sc = load_scenario(name)
    through = PointObstacle("through", 0.05, OscillatePath(np.array([0.3, 0.0, 0.6]),
                                                           np.array([0.3, 0.05, 0.1]), 2.3))
    scene = Scene([*sc.build_obstacles(), through], world=sc.world, mode="kinematic",
                  noise=False, rgb=False)
    scene.reset(sc.q0_vector(scene.plant.model))
    return scene


@pytest.mark.parametrize(("name", "chain"), [("exp3", "arm_left"), ("sim5", "arm_left")])
def test_compiled_poses_equal_the_pybullet_round_trip_over_many_steps(name, chain):
    """exp3's walking, reaching operator and sim5's moving spheres, with a sphere
    through the pedestal (penetrating, its core inside: pairs left to pybullet), the
    robot driven by random
    commands, 150 queries 25 steps apart: the distances and closest points from the
    obstacles' own poses equal those from the poses read back from pybullet (the
    previous path) bit for bit; the least distances equal the least of the table bit
    for bit; and pybullet's reference agrees up to its margins."""
    scene = _moving_scene(name)
    plant = scene.plant
    links = set(plant.model.chain(chain).link_names)
    rows = [i for i, n in enumerate(plant.collision_links) if n in links]
    rng = np.random.default_rng(11)
    negative = overlapping = 0
    try:
        for _ in range(150):
            u = rng.normal(0.0, 0.5, plant.model.n)
            for _ in range(25):
                scene.step(u)
            fast = scene.closest_distances()
            least = scene.least_distances(links)
            scene.sync()
            back = plant.closest_distances()  # poses read back from pybullet
            for a, b in ((fast.d, back.d), (fast.on_robot, back.on_robot),
                         (fast.on_obstacle, back.on_obstacle)):
                np.testing.assert_array_equal(_bits(a), _bits(b))
            assert _bits(np.array(least.robot)) == _bits(np.array(fast.d.min()))
            assert _bits(np.array(least.links)) == _bits(np.array(fast.d[rows].min()))
            ref = plant.closest_distances(method="pybullet")
            np.testing.assert_array_equal(np.isfinite(fast.d), np.isfinite(ref.d))
            fin = np.isfinite(ref.d)
            assert np.all(ref.d[fin] - fast.d[fin] >= -1e-6)
            assert np.all(ref.d[fin] - fast.d[fin] <= 0.0015)
            negative += int((fast.d < 0).any())
            overlapping += int((fast.d == ref.d)[fin & (fast.d < 0)].any())
    finally:
        scene.close()
    assert negative > 20 and overlapping > 5  # both penetrating cases were met


def test_least_distances_leave_overlapping_cores_to_pybullet():
    """A box core inside the pedestal (pybullet's depth) and a sphere 2 cm into it
    (exact): the least over all links and over the base alone are the table's."""
    scene = Scene([], mode="kinematic", noise=False, rgb=False)
    plant = scene.plant
    plant.reset(np.zeros(plant.model.n))
    plant.add_obstacle("ball", [ball_in_pedestal(plant)])
    block = block_in_pedestal(plant)
    try:
        d = scene.closest_distances()
        least = scene.least_distances({"base_link"})
        assert least == (d.d.min(), d.d.min()) and least.robot == pytest.approx(-0.02)
        plant.add_obstacle("block", [block])
        d = scene.closest_distances()
        least = scene.least_distances({"base_link"})
        i = d.links.index("base_link")
        assert d.d[i, 1] < -0.05  # pybullet's penetration depth
        assert least.robot == d.d.min() and least.links == d.d[i].min() == d.d[i, 1]
        assert plant.least_distances({"base_link"}, method="pybullet").links == \
            plant.closest_distances(method="pybullet").d[i].min()
    finally:
        scene.close()
