"""Base-frame target position from forward kinematics, p_b = k(θ) (§4.1, (H1))."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from hri_tools.calibration.errors import ObservationError
from hri_tools.robot.model import RobotModel

Array = NDArray[np.float64]


def moving_joints(robot: RobotModel, link: str) -> tuple[str, ...]:
    """Movable joints between the root and ``link`` (the only ones that move it)."""
    desc = robot.description
    if link not in desc.links:
        raise ObservationError(f"robot {robot.name}: unknown target link {link!r}")
    by_child = {j.child: j for j in desc.joints}
    names: list[str] = []
    cur = link
    while cur in by_child:
        j = by_child[cur]
        if j.movable:
            names.append(j.name)
        cur = j.parent
    return tuple(reversed(names))


def target_positions(robot: RobotModel, rows: Sequence[Mapping[str, float]], link: str,
                     where: str = "observations") -> Array:
    """Target centre (N, 3) in the base frame for each joint-value mapping.

    Every joint that moves ``link`` must be present; joints that do not move it
    are irrelevant to p_b and are set to 0.
    """
    need = moving_joints(robot, link)
    out = np.empty((len(rows), 3))
    for i, row in enumerate(rows):
        missing = [n for n in need if n not in row]
        if missing:
            raise ObservationError(f"{where}: row {i + 1}: missing joint values for "
                                   f"{link}: {', '.join(missing)}")
        q = np.zeros(robot.n)
        for n in need:
            q[robot.joint_index(n)] = float(row[n])
        out[i] = robot.link_poses(q)[link][:3, 3]
    return out


def target_positions_q(robot: RobotModel, q: NDArray[np.float64], link: str) -> Array:
    """Target centre (N, 3) in the base frame for full joint vectors q (N, n)."""
    Q = np.atleast_2d(np.asarray(q, dtype=float))
    return np.array([robot.link_poses(qi)[link][:3, 3] for qi in Q])
