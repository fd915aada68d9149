"""Logged joint values beyond a sane bound of the URDF limits are refused (issue 14)."""

from __future__ import annotations

import math

import numpy as np

from hri_tools.robot.limits import (
    SANE_ABSOLUTE_MARGIN,
    SANE_RANGE_FRACTION,
    insane_joints,
    sane_bounds,
)


def test_sane_bounds_widen_finite_limits_and_leave_continuous_joints_open():
    lo, hi = sane_bounds([-1.0, 0.0, -np.inf, 0.0], [1.0, 0.04, np.inf, 0.0])
    m0 = SANE_RANGE_FRACTION * 2.0 + SANE_ABSOLUTE_MARGIN
    m1 = SANE_RANGE_FRACTION * 0.04 + SANE_ABSOLUTE_MARGIN
    assert np.allclose(lo[:2], [-1.0 - m0, -m1]) and np.allclose(hi[:2], [1.0 + m0, 0.04 + m1])
    assert lo[2] == -np.inf and hi[2] == np.inf  # continuous
    assert lo[3] == -np.inf and hi[3] == np.inf  # no range given


def test_insane_joints_names_each_offender(robot):  # type: ignore[no-untyped-def]
    q = (robot.lower + robot.upper) / 2
    assert insane_joints(robot.joint_names, q, robot.lower, robot.upper) == []
    q_edge = robot.upper + 0.99 * (SANE_RANGE_FRACTION * (robot.upper - robot.lower)
                                   + SANE_ABSOLUTE_MARGIN)
    assert insane_joints(robot.joint_names, q_edge, robot.lower, robot.upper) == []
    q[2] = 1e300
    q[4] = math.nan
    bad = insane_joints(robot.joint_names, q, robot.lower, robot.upper)
    assert [v.joint for v in bad] == [robot.joint_names[2], robot.joint_names[4]]
    assert bad[0].value == 1e300 and bad[0].bound > robot.upper[2]
    assert math.isnan(bad[1].bound)
