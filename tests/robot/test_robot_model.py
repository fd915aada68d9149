"""The stand-in URDF, the chains, limits, and reachability of p_0."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.robot import (
    URDF_PATH,
    RobotError,
    build_urdf,
    joint_names,
    limit_margin,
    parse_urdf,
    solve_ik,
    violations,
)

P0 = [0.816, 0.656, 1.337]


def test_shipped_urdf_is_the_generator_output():
    assert URDF_PATH.read_text() == build_urdf()


def test_fifteen_revolute_joints_with_spec_limits(robot):
    assert robot.n == 15
    assert list(robot.joint_names) == joint_names()
    assert all(j.type == "revolute" for j in robot.joints)
    lim = dict(zip(robot.joint_names, robot.upper, strict=True))
    vel = dict(zip(robot.joint_names, robot.velocity, strict=True))
    assert lim["torso_joint_b1"] == 2.967 and vel["torso_joint_b1"] == 2.269
    assert lim["arm_right_joint_2_l"] == 1.90 and vel["arm_left_joint_7_t"] == 6.97
    np.testing.assert_array_equal(robot.lower, -robot.upper)


def test_pedestal_puts_waist_at_0_9m(robot):
    poses = robot.link_poses(np.zeros(15))
    np.testing.assert_allclose(poses["torso_link_b1"][:3, 3], [0, 0, 0.9])


def test_target_sphere_on_left_tool(robot):
    desc = robot.description
    j = next(j for j in desc.joints if j.child == "arm_left_target")
    assert j.parent == "arm_left_link_tool0" and j.type == "fixed"
    assert 'sphere radius="0.04"' in URDF_PATH.read_text()


def test_chains_have_eight_joints(robot):
    for name in ("arm_left", "arm_right"):
        c = robot.chain(name)
        assert c.n == 8 and c.joint_names[0] == "torso_joint_b1"
        assert all(n.startswith(name) for n in c.joint_names[1:])


def test_p0_is_reachable_well_inside_limits(robot):
    chain = robot.chain("arm_left")
    res = solve_ik(chain, P0, np.zeros(chain.n), centering=1.0, max_iter=3000)
    assert res.converged and res.position_error < 1e-9
    assert limit_margin(res.q, chain.lower, chain.upper).min() >= 0.5
    np.testing.assert_allclose(chain.link_pose(res.q)[:3, 3], P0, atol=1e-9)


def test_errors_name_what_is_wrong(robot):
    chain = robot.chain("arm_left")
    with pytest.raises(RobotError, match="expected 8 joint values, got 7"):
        chain.link_pose(np.zeros(7))
    with pytest.raises(RobotError, match="unknown link 'nope'"):
        chain.link_pose(np.zeros(8), "nope")
    with pytest.raises(RobotError, match="unknown chain 'arm_middle'"):
        robot.chain("arm_middle")
    with pytest.raises(RobotError, match="must be finite"):
        chain.link_pose(np.full(8, np.nan))
    with pytest.raises(RobotError, match="unknown link 'arm_left_link_3_e'"):
        robot.chain("arm_right").link_pose(np.zeros(8), "arm_left_link_3_e")


def test_bad_urdf_text():
    with pytest.raises(RobotError, match="not valid XML"):
        parse_urdf("<robot><link></robot>", "x.urdf")
    with pytest.raises(RobotError, match="unknown link 'b'"):
        parse_urdf('<robot name="r"><link name="a"/><joint name="j" type="fixed">'
                   '<parent link="a"/><child link="b"/></joint></robot>', "x.urdf")


def test_limit_checks(robot):
    q = np.zeros(15)
    q[2] = 2.0  # arm_left_joint_2_l limit 1.90
    v = violations(robot.joint_names, q, robot.lower, robot.upper)
    assert [(x.joint, x.kind) for x in v] == [("arm_left_joint_2_l", "position")]
    qd = np.zeros(15)
    qd[0] = -3.0
    v = violations(robot.joint_names, np.zeros(15), robot.lower, robot.upper, qd, robot.velocity)
    assert [(x.joint, x.kind) for x in v] == [("torso_joint_b1", "velocity")]
    np.testing.assert_allclose(limit_margin([0.0, 1.0, -2.0], [-2, -2, -2], [2, 2, 2]),
                               [1.0, 0.5, 0.0])


def test_segments_follow_joint_origins(robot, rng):
    q = rng.uniform(robot.lower, robot.upper)
    seg = robot.segments(q)
    poses = robot.link_poses(q)
    k = seg.names.index("arm_left_link_3_e")
    np.testing.assert_allclose(seg.ends[k, 0], poses["arm_left_link_3_e"][:3, 3])
    np.testing.assert_allclose(seg.ends[k, 1], poses["arm_left_link_4_u"][:3, 3])
    assert seg.radii[k] == 0.08
    assert len(seg.names) == 2 + 2 * 7


def test_non_finite_joint_values_are_refused_on_every_path(robot):
    chain = robot.chain("arm_left")
    q = np.zeros(8)
    q[3] = np.inf
    for call in (chain.frames, chain.fk_jacobian, chain.link_pose, chain.jacobian):
        with pytest.raises(RobotError, match="must be finite"):
            call(q)
    with pytest.raises(RobotError, match="must be finite"):
        robot.link_poses(np.full(15, np.nan))
