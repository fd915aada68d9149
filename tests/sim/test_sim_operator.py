"""The operator made of primitives: placement, walking, reaching."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.sim._bullet import Bullet
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.operator import LIMBS, operator_from_dict, two_link_arm

SPEC = {"name": "op", "kind": "operator", "face": [0.0, 0.0],
        "path": {"type": "keyframes", "times": [0.0, 2.0], "points": [[2, 0, 0], [1, 0, 0]]},
        "reach": {"times": [2.0, 3.0], "values": [0.0, 1.0]},
        "reach_target": [0.6, -0.1, 1.3], "arm": "right"}


def _limbs(op, t):
    names = [p.name for p in op.parts()]
    return dict(zip(names, op.placements(t), strict=True))


def test_parts_and_ground_truth_pose():
    op = operator_from_dict(SPEC, "o")
    assert [p.name for p in op.parts()] == [
        "torso", "head", "left_upper_arm", "left_forearm", "left_thigh", "left_shin",
        "right_upper_arm", "right_forearm", "right_thigh", "right_shin", "pelvis"]
    T = op.pose(3.0)
    np.testing.assert_allclose(T[:3, 3], [1.0, 0.0, 1.21])
    np.testing.assert_allclose(T[:3, 0], [-1, 0, 0], atol=1e-12)  # faces the face point


def test_reaching_hand_gets_to_the_target():
    op = operator_from_dict(SPEC, "o")
    b = Bullet()
    bodies = op.build(b)
    assert len(bodies) == 11
    idx = [p.name for p in op.parts()].index("right_forearm")
    r_forearm = op.parts()[idx].size["radius"]
    for t, want in ((2.0, False), (3.0, True)):
        op.update(t)
        # distance from the target to the forearm capsule's surface (pybullet)
        col = b.call("createCollisionShape", b.p.GEOM_SPHERE, radius=0.001)
        probe = b.call("createMultiBody", baseMass=0.0, baseCollisionShapeIndex=col,
                       basePosition=op.reach_target.tolist())
        d = min(c[8] for c in b.call("getClosestPoints", probe, bodies[idx], 2.0))
        b.call("removeBody", probe)
        if want:  # the hand (capsule end, r/2 beyond the wrist) touches the target
            assert d < r_forearm
        else:
            assert d > 0.3
    b.close()


def testtwo_link_arm_arm_keeps_lengths_and_bends_down():
    S = np.array([0.0, 0.0, 1.4])
    for goal in ([0.4, 0.1, 1.3], [0.2, 0.0, 1.0], [2.0, 0.0, 1.4]):
        goal = np.array(goal)
        elbow, hand = two_link_arm(S, goal, 0.30, 0.27)
        assert np.linalg.norm(elbow - S) == pytest.approx(0.30)
        assert np.linalg.norm(hand - elbow) == pytest.approx(0.27)
        if np.linalg.norm(goal - S) < 0.57:
            np.testing.assert_allclose(hand, goal, atol=1e-9)
            mid = S + (goal - S) * (np.dot(elbow - S, goal - S) / np.dot(goal - S, goal - S))
            assert elbow[2] < mid[2]  # the elbow hangs below the shoulder-hand line
        else:  # out of reach: straight toward the goal
            np.testing.assert_allclose((hand - S) / 0.57, (goal - S) / np.linalg.norm(goal - S))


def test_legs_swing_while_walking_only():
    op = operator_from_dict(SPEC, "o")
    walking = _limbs(op, 0.3)["left_thigh"][0][0] - _limbs(op, 0.3)["right_thigh"][0][0]
    standing = _limbs(op, 2.5)["left_thigh"][0][0] - _limbs(op, 2.5)["right_thigh"][0][0]
    assert abs(walking) > 0.02 and abs(standing) < 1e-9
    assert LIMBS["upper_arm"][0] + LIMBS["forearm"][0] == pytest.approx(0.57)


def test_bad_operator():
    with pytest.raises(ScenarioError, match="arm: 'middle' is not one of left, right"):
        operator_from_dict({**SPEC, "arm": "middle"}, "o")
    with pytest.raises(ScenarioError, match=r"reach\.times: must be strictly increasing"):
        operator_from_dict({**SPEC, "reach": {"times": [1, 1], "values": [0, 1]}}, "o")
    with pytest.raises(ScenarioError, match=r"o\.path: missing"):
        operator_from_dict({"name": "op"}, "o")
