"""The compiled ground truth against pybullet's closest points (the reference)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet_data
import pytest
from sim_bodies import ball_in_pedestal, block_in_pedestal, box, sphere

from hri_tools.config import RobotConfig
from hri_tools.robot import load_robot
from hri_tools.sim.obstacles import make_body
from hri_tools.sim.plant import Plant
from hri_tools.sim.scenarios import load_scenario
from hri_tools.sim.scene import Scene

#: Bullet's collision margin (m): boxes and cylinders keep their size with edges
#: rounded by it; a mesh's convex hull is inflated by it
MARGIN = 0.001
#: the most a margin-rounded edge or corner pair can add: (√3 − 1) × both margins
EDGE = (np.sqrt(3) - 1) * 2 * MARGIN


def _check_points(d) -> None:
    """Finite distances have finite closest points |d| apart; the rest are inf/NaN."""
    fin = np.isfinite(d.d)
    assert not np.isnan(d.d).any()
    assert np.isfinite(d.on_robot[fin]).all() and np.isfinite(d.on_obstacle[fin]).all()
    assert np.isnan(d.on_robot[~fin]).all()
    sep = np.linalg.norm(d.on_robot - d.on_obstacle, axis=-1)
    np.testing.assert_allclose(sep[fin], np.abs(d.d[fin]), atol=1e-6)


def test_stand_in_with_the_operator_matches_pybullet():
    """exp1's operator and a sphere, 60 random configurations and times (seed 21):
    within 1e-6 m where the nearest features are faces or sides (tested one by one in
    tests/geometry/test_geometry_convex_distance.py), else farther in
    pybullet by at most its margins' rounding; the same pairs in range."""
    sc = load_scenario("exp1")
    rng = np.random.default_rng(21)
    scene = Scene(sc.build_obstacles(), world=sc.world, mode="kinematic", noise=False,
                  rgb=False)
    plant = scene.plant
    ball = make_body(plant.bullet, "sphere", {"radius": 0.06}, [1, 0, 0, 1])
    plant.add_obstacle("ball", [ball])
    m = plant.model
    diffs = []
    try:
        for _ in range(60):
            plant.reset(rng.uniform(m.lower, m.upper), t=rng.uniform(0.0, sc.duration))
            plant.bullet.call("resetBasePositionAndOrientation", ball,
                              rng.uniform([0.2, -0.8, 0.6], [1.0, 0.8, 1.8]).tolist(),
                              [0, 0, 0, 1])
            fast = scene.closest_distances()
            ref = plant.closest_distances(method="pybullet")
            assert fast.links == ref.links and fast.obstacles == ref.obstacles
            np.testing.assert_array_equal(np.isfinite(fast.d), np.isfinite(ref.d))
            _check_points(fast)
            fin = np.isfinite(ref.d) & (ref.d > 0)
            diffs.append((ref.d - fast.d)[fin])
    finally:
        scene.close()
    diffs = np.concatenate(diffs)
    assert diffs.min() >= -1e-6 and diffs.max() <= EDGE + 1e-6
    # exact where a face or side is nearest (in random poses most nearest features of
    # the links' cylinders are rims: 7% of the pairs here are exact)
    assert np.mean(np.abs(diffs) <= 1e-6) > 0.03
    assert diffs.max() > 1e-4  # the margin shows somewhere


def test_penetration_depth_exact_for_a_sphere_and_from_pybullet_inside_a_core():
    plant = Plant("kinematic")
    plant.reset(np.zeros(plant.model.n))
    plant.add_obstacle("ball", [ball_in_pedestal(plant)])
    plant.add_obstacle("block", [block_in_pedestal(plant)])
    # one obstacle of both: the sphere's exact −0.02 m must not hide the block's overlap
    plant.add_obstacle("both", [sphere(plant, 0.05, (-0.16, 0.0, 0.5)),
                                box(plant, 0.05, (-0.1, 0.0, 0.7))])
    try:
        fast = plant.closest_distances()
        ref = plant.closest_distances(method="pybullet")
        i = fast.links.index("base_link")
        assert fast.d[i, 0] == pytest.approx(-0.02, abs=1e-9)
        assert ref.d[i, 0] == pytest.approx(-0.02, abs=1e-6)
        np.testing.assert_allclose(fast.on_robot[i, 0], [0.13, 0, 0.5], atol=1e-9)
        # the overlapping pair is pybullet's own answer (its penetration depth)
        assert fast.d[i, 1] < -0.05
        assert fast.d[i, 1] == ref.d[i, 1]
        np.testing.assert_array_equal(fast.on_robot[i, 1], ref.on_robot[i, 1])
        assert fast.d[i, 2] == ref.d[i, 2] < -0.05
    finally:
        plant.close()


def test_beyond_the_range_is_inf_as_in_pybullet():
    plant = Plant("kinematic")
    plant.reset(np.zeros(plant.model.n))
    plant.add_obstacle("ball", [sphere(plant, 0.05, (1.5, 0.0, 1.0))])
    try:
        for r in (0.3, 1.0, 5.0):
            fast, ref = plant.closest_distances(r), plant.closest_distances(r, method="pybullet")
            np.testing.assert_array_equal(np.isfinite(fast.d), np.isfinite(ref.d))
            assert np.all(fast.d[np.isfinite(fast.d)] <= r)
        assert np.isinf(plant.closest_distances(0.3).d).any()
    finally:
        plant.close()


@pytest.mark.parametrize("rel", ["franka_panda/panda.urdf", "kuka_iiwa/model.urdf",
                                 "xarm/xarm6_robot.urdf"])
def test_pybullet_data_robots_mesh_hulls(rel):
    """Mesh links (convex hulls of their vertices): pybullet's hull is inflated by its
    margin, so it is nearer by 1 mm (within its own GJK tolerance, 5e-5 m); seed 22.
    The least distances (what the replay and the simulation ask for) are the table's,
    bit for bit, over every link and over every other one. pybullet_data's xArm 6 has
    V-HACD meshes (several convex pieces per file: a hull each, as Bullet loads them)."""
    urdf = str(Path(pybullet_data.getDataPath()) / rel)
    model = load_robot(RobotConfig(urdf=urdf, chains={}, segments={}))
    plant = Plant("kinematic", model=model)
    rng = np.random.default_rng(22)
    bodies = [make_body(plant.bullet, "sphere", {"radius": 0.05}, [1, 0, 0, 1]),
              make_body(plant.bullet, "capsule", {"radius": 0.04, "length": 0.3}, [1, 0, 0, 1]),
              make_body(plant.bullet, "box", {"halfExtents": [0.1, 0.15, 0.2]}, [1, 0, 0, 1])]
    for k, body in enumerate(bodies):
        plant.add_obstacle(f"o{k}", [body])
    diffs = []
    try:
        for _ in range(40):
            plant.reset(rng.uniform(model.lower, model.upper))
            for body in bodies:
                qq = rng.normal(size=4)
                plant.bullet.call("resetBasePositionAndOrientation", body,
                                  rng.uniform([-0.8, -0.8, 0.0], [0.8, 0.8, 1.2]).tolist(),
                                  (qq / np.linalg.norm(qq)).tolist())
            fast = plant.closest_distances()
            ref = plant.closest_distances(method="pybullet")
            _check_points(fast)
            some = set(fast.links[::2])
            least = plant.least_distances(some)
            rows = [i for i, n in enumerate(fast.links) if n in some]
            assert (least.robot, least.links) == (fast.d.min(), fast.d[rows].min())
            alone = plant.least_distances(some, robot=False)  # the others not computed
            assert alone.links == least.links and np.isnan(alone.robot)
            fin = np.isfinite(ref.d) & (ref.d > 0)
            diffs.append((fast.d - ref.d)[fin])
    finally:
        plant.close()
    diffs = np.concatenate(diffs)
    assert len(diffs) > 300
    assert np.median(diffs) == pytest.approx(MARGIN, abs=5e-5)
    # less where the box obstacle's rounded edge or corner is nearest
    assert diffs.min() > (2 - np.sqrt(3)) * MARGIN - 5e-5 and diffs.max() < MARGIN + 5e-5


INERTIAL = ('<inertial><mass value="1"/>'
            '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>')
URDF = f"""<robot name="probe">
  <link name="root">{INERTIAL}
    <collision><origin xyz="0 0 0.1"/><geometry><sphere radius="0.08"/></geometry>
    </collision></link>
  <link name="arm">{INERTIAL}
    <collision><origin xyz="0.2 0 0" rpy="0 1.5708 0"/>
      <geometry><capsule radius="0.04" length="0.3"/></geometry></collision>
    <collision><origin xyz="0.45 0 0"/><geometry><box size="0.1 0.06 0.08"/></geometry>
    </collision></link>
  <joint name="j" type="revolute"><parent link="root"/><child link="arm"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
</robot>
"""


def test_sphere_and_capsule_links_and_an_unsupported_obstacle(tmp_path):
    """A robot of a sphere, a capsule and a box (seed 23): exact against pybullet where
    faces are nearest; an obstacle of a plane (no primitive here) and a sphere is
    pybullet's, unchanged, in the table and in the least distances too."""
    path = tmp_path / "probe.urdf"
    path.write_text(URDF)
    model = load_robot(RobotConfig(urdf=str(path), chains={}, segments={}))
    plant = Plant("kinematic", model=model)
    ball = make_body(plant.bullet, "sphere", {"radius": 0.05}, [1, 0, 0, 1])
    stick = make_body(plant.bullet, "capsule", {"radius": 0.03, "length": 0.2}, [1, 0, 0, 1])
    plant.add_obstacle("ball", [ball])
    plant.add_obstacle("stick", [stick])
    b = plant.bullet
    plane = b.call("createMultiBody", baseMass=0.0, basePosition=[0, 0, -3.0],
                   baseCollisionShapeIndex=b.call("createCollisionShape", b.p.GEOM_PLANE))
    pebble = make_body(plant.bullet, "sphere", {"radius": 0.04}, [1, 0, 0, 1])
    plant.add_obstacle("floor", [plane, pebble])  # a supported body beside an unsupported
    some = set(plant.closest_distances().links[::2])
    rng = np.random.default_rng(23)
    exact = 0
    try:
        for _ in range(60):
            plant.reset(rng.uniform(model.lower, model.upper))
            for body in (ball, stick, pebble):
                qq = rng.normal(size=4)
                plant.bullet.call("resetBasePositionAndOrientation", body,
                                  rng.uniform([-0.7, -0.7, 0.0], [0.7, 0.7, 0.7]).tolist(),
                                  (qq / np.linalg.norm(qq)).tolist())
            fast = plant.closest_distances()
            ref = plant.closest_distances(method="pybullet")
            _check_points(fast)
            assert np.isfinite(fast.d[:, 2]).all()
            np.testing.assert_array_equal(fast.d[:, 2], ref.d[:, 2])  # the floor: pybullet's
            least = plant.least_distances(some)
            rows = [i for i, n in enumerate(fast.links) if n in some]
            assert (least.robot, least.links) == (fast.d.min(), fast.d[rows].min())
            gap = (ref.d - fast.d)[:, :2]
            assert gap.min() >= -1e-6 and gap.max() <= EDGE + 1e-6
            exact += int(np.sum(np.abs(gap) <= 1e-6))
    finally:
        plant.close()
    assert exact > 100  # the sphere and capsule links: no margin, exact
