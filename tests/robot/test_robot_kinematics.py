"""FK and Jacobians against pybullet, finite differences and a plain product of
the spec's joint transforms."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from hri_tools.robot import URDF_PATH, RobotModel

N_CONFIGS = 500
HP = math.pi / 2


def _random_q(chain, rng, n=N_CONFIGS):
    return rng.uniform(chain.lower, chain.upper, size=(n, chain.n))


@pytest.fixture(scope="module")
def bullet():
    cid = pb.connect(pb.DIRECT)
    body = pb.loadURDF(str(URDF_PATH), useFixedBase=True, physicsClientId=cid)
    names = {}
    movable = []
    for i in range(pb.getNumJoints(body, physicsClientId=cid)):
        info = pb.getJointInfo(body, i, physicsClientId=cid)
        names[info[12].decode()] = i
        if info[2] != pb.JOINT_FIXED:
            movable.append(info[1].decode())
    yield cid, body, names, movable
    pb.disconnect(cid)


def _set(cid, body, robot: RobotModel, q15):
    index = {pb.getJointInfo(body, j, physicsClientId=cid)[1].decode(): j
             for j in range(pb.getNumJoints(body, physicsClientId=cid))}
    for i, name in enumerate(robot.joint_names):
        pb.resetJointState(body, index[name], q15[i], physicsClientId=cid)


@pytest.mark.parametrize("chain_name", ["arm_left", "arm_right"])
def test_jacobian_and_link_poses_match_pybullet(robot, bullet, rng, chain_name):
    cid, body, link_index, movable = bullet
    chain = robot.chain(chain_name)
    idx = robot.chain_indices(chain_name)
    assert list(movable) == list(robot.joint_names)
    worst_j = worst_p = worst_r = 0.0
    for q in _random_q(chain, rng):
        q15 = np.zeros(robot.n)
        q15[idx] = q
        _set(cid, body, robot, q15)
        for link in (chain.tip, f"{chain_name}_link_4_u", f"{chain_name}_tool_tip"):
            point = (0.03, -0.02, 0.05)
            zeros = [0.0] * robot.n
            lin, ang = pb.calculateJacobian(body, link_index[link], point, list(q15), zeros,
                                            zeros, physicsClientId=cid)
            J_pb = np.vstack([np.array(lin), np.array(ang)])[:, idx]
            J = chain.jacobian(q, link, point)
            worst_j = max(worst_j, np.abs(J - J_pb).max())
            st = pb.getLinkState(body, link_index[link], computeForwardKinematics=True,
                                 physicsClientId=cid)
            T = chain.link_pose(q, link)
            worst_p = max(worst_p, np.abs(T[:3, 3] - np.array(st[4])).max())
            R_pb = np.array(pb.getMatrixFromQuaternion(st[5])).reshape(3, 3)
            worst_r = max(worst_r, np.abs(T[:3, :3] - R_pb).max())
    assert worst_j < 1e-9
    assert worst_p < 1e-6
    assert worst_r < 1e-6


def test_jacobian_matches_finite_differences(robot, rng):
    chain = robot.chain("arm_left")
    h = 1e-6
    worst = 0.0
    for q in _random_q(chain, rng):
        J = chain.jacobian(q)
        T0 = chain.link_pose(q)
        num = np.zeros((6, chain.n))
        for i in range(chain.n):
            dq = np.zeros(chain.n)
            dq[i] = h
            Tp, Tm = chain.link_pose(q + dq), chain.link_pose(q - dq)
            num[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T  # = Q(ω)
            num[3:, i] = [dR[2, 1], dR[0, 2], dR[1, 0]]
        worst = max(worst, np.abs(J - num).max())
    assert worst < 1e-6


def test_point_jacobian_has_zero_columns_after_its_link(robot, rng):
    chain = robot.chain("arm_left")
    q = _random_q(chain, rng, 1)[0]
    J = chain.jacobian(q, "arm_left_link_3_e", (0.01, 0.02, 0.03))
    assert np.all(J[:, 4:] == 0.0)
    assert np.all(np.abs(J[:, :4]).sum(axis=0) > 0)


# The spec's table (dia10-stand-in.md), written out here independently of the URDF.
SPEC_ROWS = [
    ((0.09996, 0.0275, 0.32214), (HP, 0, 0), -1),
    ((0, 0.0577, -0.2255), (-HP, 0, 0), -1),
    ((0, 0.1690, -0.0454), (HP, 0, 0), -1),
    ((0, -0.0085, -0.181), (-HP, 0, 0), 1),
    ((0, 0.1936, 0.0155), (HP, 0, 0), 1),
    ((0, 0.0080, -0.155), (-HP, 0, 0), 1),
    ((0, 0.168, -0.015), (HP, 0, 0), -1),
]


def _rot(axis, a):
    x, y, z = axis
    K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]], dtype=float)
    return np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * K @ K


def _tf(xyz, rpy):
    r, p, y = rpy
    Rx = _rot((1, 0, 0), r)
    Ry = _rot((0, 1, 0), p)
    Rz = _rot((0, 0, 1), y)
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry @ Rx
    T[:3, 3] = xyz
    return T


def _spec_fk(q, s):
    T = _tf((0, 0, 0.9), (0, 0, 0))
    T = T @ np.block([[_rot((0, 0, 1), q[0]), np.zeros((3, 1))], [np.zeros((1, 3)), 1]])
    for k, (xyz, rpy, sign) in enumerate(SPEC_ROWS):
        xyz = (xyz[0], xyz[1] * s, xyz[2]) if k == 0 else xyz
        rpy = (HP, 0, (s - 1) * HP) if k == 0 else rpy
        R = np.eye(4)
        R[:3, :3] = _rot((0, 0, sign * s), q[k + 1])
        T = T @ _tf(xyz, rpy) @ R
    return T @ _tf((0, 0, 0), (0, 0, -3.13))


@pytest.mark.parametrize(("chain_name", "s"), [("arm_left", 1), ("arm_right", -1)])
def test_fk_equals_plain_product_of_spec_transforms(robot, rng, chain_name, s):
    chain = robot.chain(chain_name)
    worst = 0.0
    for q in _random_q(chain, rng):
        worst = max(worst, np.abs(chain.link_pose(q) - _spec_fk(q, s)).max())
    assert worst < 1e-9


def test_spec_zero_configuration_check(robot):
    """The spec's check: joint origins at q = 0 (pedestal adds 0.9 m in z)."""
    poses = robot.link_poses(np.zeros(robot.n))
    expect = {
        "arm_left_link_1_s": (0.100, 0.028, 0.322), "arm_left_link_2_l": (0.100, 0.253, 0.380),
        "arm_left_link_3_e": (0.100, 0.422, 0.334), "arm_left_link_4_u": (0.100, 0.603, 0.326),
        "arm_left_link_5_r": (0.100, 0.797, 0.341), "arm_left_link_6_b": (0.100, 0.952, 0.349),
        "arm_left_link_tool0": (0.100, 1.120, 0.334),
    }
    for link, (x, y, z) in expect.items():
        np.testing.assert_allclose(poses[link][:3, 3], (x, y, z + 0.9), atol=6e-4)


def test_tree_fk_agrees_with_chain_fk(robot, rng):
    for chain_name in ("arm_left", "arm_right"):
        chain = robot.chain(chain_name)
        idx = robot.chain_indices(chain_name)
        for q in _random_q(chain, rng, 20):
            q15 = rng.uniform(robot.lower, robot.upper)
            q15[idx] = q
            tree = robot.link_poses(q15)
            for link, T in chain.link_poses(q).items():
                np.testing.assert_allclose(tree[link], T, atol=1e-12)


def test_manipulability_is_sqrt_det(robot, rng):
    chain = robot.chain("arm_left")
    q = _random_q(chain, rng, 1)[0]
    _, J = chain.fk_jacobian(q)
    assert chain.manipulability(q) == pytest.approx(math.sqrt(np.linalg.det(J @ J.T)))
    assert chain.manipulability(q, m=3) == pytest.approx(
        math.sqrt(np.linalg.det(J[:3] @ J[:3].T)))
    # stretched-out elbow and wrist: a singular configuration
    assert chain.manipulability(np.zeros(8)) < 1e-6 < chain.manipulability(q)
