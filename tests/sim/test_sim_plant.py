"""The plant: velocity tracking through the inner loop, limits, distances."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.sim.errors import CommandError, SimError
from hri_tools.sim.obstacles import make_body
from hri_tools.sim.plant import Plant
from hri_tools.sim.plant_kernels import limit_command
from hri_tools.sim.scenarios import load_scenario


@pytest.fixture(scope="module")
def q0(robot):
    return load_scenario("sim1").q0_vector(robot)


def test_inner_loop_tracks_a_commanded_velocity_within_1_percent(robot, q0):
    plant = Plant("inner_loop")
    plant.reset(q0)
    u = np.zeros(15)
    u[:8] = [0.1, 0.2, -0.15, 0.1, 0.3, -0.2, 0.25, 0.5]
    errors = []
    for _ in range(100):
        plant.step(("arm_left", u[:8]))
        qd = plant.qdot()
        errors.append(np.max(np.abs(qd[:8] - u[:8]) / np.abs(u[:8])))
        assert np.abs(qd[8:]).max() < 1e-6  # the uncommanded arm holds still
    # first-order settling: error (1 − K dt)^k; settled (< 1%) after 7 steps = 14 ms
    assert errors[0] > 0.3
    assert max(errors[10:]) < 0.01
    # positions integrate the measured velocity (pybullet's dynamics, not kinematics)
    q_prev = plant.q()
    plant.step(u)
    np.testing.assert_allclose(plant.q() - q_prev, plant.qdot() * plant.dt, atol=1e-9)
    plant.close()


def test_kinematic_mode_integrates_3_1_exactly(q0):
    plant = Plant("kinematic")
    plant.reset(q0)
    u = np.linspace(-0.3, 0.3, 15)
    for _ in range(50):
        plant.step(u)
    np.testing.assert_allclose(plant.q(), q0 + 50 * plant.dt * u, atol=1e-12)
    np.testing.assert_allclose(plant.qdot(), u)
    assert plant.t_ns == 50 * 2_000_000
    plant.close()


def test_velocity_scaling_keeps_the_direction():
    lo, hi, vmax = -np.ones(3) * 3, np.ones(3) * 3, np.array([1.0, 2.0, 4.0])
    u, s, cut = limit_command(np.array([3.0, 2.0, -2.0]), np.zeros(3), np.zeros(3), lo, hi,
                              vmax, 0.002, 1.0)
    assert s == pytest.approx(1 / 3)
    np.testing.assert_allclose(u, [1.0, 2 / 3, -2 / 3])
    assert not cut.any()


def test_analytic_inner_loop_equals_pybullet_dynamics(robot, rng):
    """Inverse dynamics then pybullet's forward dynamics give θ̈ = K (u − θ̇): the
    closed form θ̇' = (1 − α) θ̇ + α u, θ' = θ + θ̇' dt is the same plant, limits and
    stops included."""
    a, b = Plant("inner_loop"), Plant("inner_loop", dynamics="analytic")
    stops = 0
    for _ in range(6):
        q = rng.uniform(0.9 * robot.lower, 0.9 * robot.upper)
        a.reset(q)
        b.reset(q)
        for k in range(400):
            if k % 100 == 0:  # up to 3× the velocity limits: scaling and position stops
                u = rng.uniform(-3, 3, 15) * robot.velocity
            ia, ib = a.step(u), b.step(u)
            assert ia.stopped == ib.stopped and ia.scale == ib.scale
            np.testing.assert_allclose(b.q(), a.q(), rtol=0, atol=1e-9)
            np.testing.assert_allclose(b.qdot(), a.qdot(), rtol=0, atol=1e-9)
            stops += len(ia.stopped)
    assert stops > 100
    a.close()
    b.close()


@pytest.mark.parametrize(("mode", "dynamics"), [("kinematic", "pybullet"),
                                                ("inner_loop", "analytic")])
def test_pybullet_state_is_written_when_read(robot, q0, mode, dynamics):
    """Without pybullet dynamics the state reaches pybullet only when pybullet is read:
    a query that reads it (the obstacles' poses, the reference), fetching
    ``plant.bullet``."""
    plant = Plant(mode, dynamics=dynamics)
    plant.reset(q0)
    body = make_body(plant.bullet, "sphere", {"radius": 0.05}, [1, 0, 0, 1],
                     np.array([0.9, 0.75, 1.3]))
    plant.add_obstacle("ball", [body])
    u = np.zeros(15)
    u[:8] = [0.2, -0.3, 0.25, 0.3, -0.4, 0.3, 0.5, 0.6]
    kept = plant.bullet  # a handle kept across steps
    p, cid = kept.p, kept.cid
    for _ in range(100):
        plant.step(u)

    def in_pybullet():
        return np.array([s[0] for s in p.getJointStates(plant.body, plant._idx,
                                                        physicsClientId=cid)])

    assert np.abs(in_pybullet() - plant.q()).max() > 0.01  # not written yet
    d = plant.closest_distances()  # no scene: the obstacle's pose read from pybullet
    np.testing.assert_array_equal(in_pybullet(), plant.q())
    for _ in range(100):
        plant.step(u)
    assert np.abs(in_pybullet() - plant.q()).max() > 0.01
    plant.bullet  # noqa: B018 - fetching the client syncs it
    np.testing.assert_array_equal(in_pybullet(), plant.q())
    d = plant.closest_distances()
    d_ref = plant.closest_distances(method="pybullet")
    # the same state: equal but for Bullet's rounded edges (tests/sim/test_sim_truth_distance.py)
    assert np.all((d_ref.d - d.d >= -1e-6) & (d_ref.d - d.d <= 0.0015))
    fresh = Plant("inner_loop")
    fresh.reset(plant.q())
    other = make_body(fresh.bullet, "sphere", {"radius": 0.05}, [1, 0, 0, 1],
                      np.array([0.9, 0.75, 1.3]))
    fresh.add_obstacle("ball", [other])
    np.testing.assert_allclose(d.d, fresh.closest_distances().d, atol=1e-9)
    plant.close()
    fresh.close()


@pytest.mark.parametrize(("mode", "dynamics"), [("inner_loop", "pybullet"),
                                                ("inner_loop", "analytic"),
                                                ("kinematic", "pybullet")])
def test_limits_are_never_exceeded(robot, mode, dynamics, rng):
    plant = Plant(mode, dynamics=dynamics)
    closest = np.inf
    for trial in range(8):
        q = rng.uniform(0.9 * robot.lower, 0.9 * robot.upper)
        plant.reset(q)
        u = np.zeros(15)
        for k in range(500):
            if k % 100 == 0:  # new random command, up to 3× the velocity limits
                u = rng.uniform(-3, 3, 15) * robot.velocity
            info = plant.step(u)
            q, qd = plant.q(), plant.qdot()
            assert (q >= robot.lower).all() and (q <= robot.upper).all(), (trial, k)
            assert (np.abs(qd) <= robot.velocity * (1 + 1e-9)).all(), (trial, k)
            assert (np.abs(info.u) <= robot.velocity * (1 + 1e-12)).all()
            closest = min(closest, float(np.minimum(q - robot.lower, robot.upper - q).min()))
    # commands this large push joints onto their limits: they stop there
    assert closest < 1e-9
    plant.close()


def test_closest_distances_match_geometry(robot):
    plant = Plant("kinematic")
    plant.reset(np.zeros(15))
    # the pedestal is a 0.26 × 0.26 × 0.9 m box on the floor at the origin
    body = make_body(plant.bullet, "sphere", {"radius": 0.05}, [1, 0, 0, 1],
                     np.array([0.5, 0.0, 0.5]))
    plant.add_obstacle("ball", [body])
    d = plant.closest_distances()
    i = d.links.index("base_link")
    assert d.d[i, 0] == pytest.approx(0.5 - 0.13 - 0.05, abs=1e-6)
    np.testing.assert_allclose(d.on_robot[i, 0], [0.13, 0.0, 0.5], atol=1e-6)
    assert d.minimum()[0] == pytest.approx(d.d[:, 0].min())
    # links without geometry (frames) are not listed; the arm links are
    assert "arm_left_tool_tip" not in d.links and "arm_left_link_4_u" in d.links
    plant.close()


def test_bad_commands_are_one_line_errors(q0):
    plant = Plant("kinematic")
    with pytest.raises(CommandError, match="expected 15 joint velocities, got 3"):
        plant.step(np.zeros(3))
    with pytest.raises(CommandError, match="chain arm_left: expected 8 values"):
        plant.step(("arm_left", np.zeros(7)))
    with pytest.raises(CommandError, match="finite"):
        plant.step(np.full(15, np.nan))
    with pytest.raises(CommandError, match="outside the limits of torso_joint_b1"):
        plant.reset(np.r_[4.0, np.zeros(14)])
    with pytest.raises(CommandError, match="not one of"):
        Plant("dynamic")
    with pytest.raises(CommandError, match="distance method 'gjk' is not one of"):
        plant.closest_distances(method="gjk")
    with pytest.raises(CommandError, match="dynamics 'bullet' is not one of"):
        Plant("inner_loop", dynamics="bullet")
    with pytest.raises(CommandError, match="gain"):
        Plant("inner_loop", dt=0.01, gain=250.0)
    plant.close()


@pytest.mark.parametrize("mode", ["inner_loop", "kinematic"])
def test_chain_command_equals_the_full_vector(robot, mode, rng):
    a, b = Plant(mode, dynamics="analytic"), Plant(mode, dynamics="analytic")
    idx = robot.chain_indices("arm_left")
    q = rng.uniform(0.8 * robot.lower, 0.8 * robot.upper)
    a.reset(q)
    b.reset(q)
    for _ in range(300):
        uc = rng.uniform(-2, 2, len(idx)) * robot.velocity[idx]  # cut and scaled at times
        full = np.zeros(15)
        full[idx] = uc
        ia, ib = a.step(("arm_left", uc)), b.step(full)
        np.testing.assert_array_equal(a.q(), b.q())
        np.testing.assert_array_equal(a.qdot(), b.qdot())
        np.testing.assert_array_equal(ia.u, ib.u)
        assert (ia.scale, ia.stopped) == (ib.scale, ib.stopped)
    with pytest.raises(CommandError, match="finite"):
        a.step(("arm_left", np.full(len(idx), np.inf)))
    a.close()
    b.close()


def test_closed_form_state_round_trip(robot, q0):
    """What a compiled loop reads (state, closed_form) and writes back (set_state)."""
    plant = Plant("inner_loop", dynamics="analytic")
    plant.reset(q0)
    step = plant.closed_form()
    assert step is not None and step.alpha == plant.alpha and not step.kinematic
    q, qd = plant.state()
    q[0] += 0.01  # a copy: the plant is unchanged
    assert plant.q()[0] == q0[0]
    plant.set_state(q, qd + 0.5, 3)
    assert plant.q()[0] == q0[0] + 0.01 and plant.qdot()[0] == 0.5 and plant.steps == 3
    assert plant.t_ns == 3 * plant.dt_ns
    plant.close()
    dyn = Plant("inner_loop", dynamics="pybullet")
    assert dyn.closed_form() is None
    with pytest.raises(SimError, match="pybullet"):
        dyn.set_state(q, qd, 1)
    dyn.close()
