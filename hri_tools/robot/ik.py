"""Numerical inverse kinematics: damped least squares with a pull to mid-range.

Not part of the dissertation's controller; used to find start configurations
(p_0) and calibration poses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry import quaternion as quat
from hri_tools.robot.chain import Chain

Array = NDArray[np.float64]


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`solve_ik`."""

    q: Array
    position_error: float
    orientation_error: float
    iterations: int
    converged: bool


def solve_ik(chain: Chain, p_target: ArrayLike, q0: ArrayLike, *,
             R_target: ArrayLike | None = None, link: str | None = None,
             tol: float = 1e-9, max_iter: int = 500, damping: float = 1e-3,
             centering: float = 0.5) -> IKResult:
    """Reach ``p_target`` (and ``R_target`` if given) with ``link`` (default: tip).

    Each step solves the damped least-squares problem for the task error and
    adds ``centering`` × the null-space projection of a pull toward the middle
    of each joint's range (dropped within 1 µm of the goal); steps are clipped
    to the joint limits.
    """
    p_target = np.asarray(p_target, dtype=float)
    q = np.clip(np.asarray(q0, dtype=float).copy(), chain.lower, chain.upper)
    mid = (chain.lower + chain.upper) / 2
    half = (chain.upper - chain.lower) / 2
    q_d = quat.from_matrix(R_target) if R_target is not None else None
    link = link or chain.tip
    ep = eo = np.inf
    for it in range(1, max_iter + 1):
        frames = chain.frames(q)
        T = chain.link_pose(q, link, frames)
        J = chain.jacobian_at(q, link, T[:3, 3], frames)
        e = p_target - T[:3, 3]
        ep = float(np.linalg.norm(e))
        if q_d is not None:
            e_o = quat.orientation_error(q_d, quat.from_matrix(T[:3, :3]))
            eo = float(np.linalg.norm(e_o))
            e = np.concatenate([e, e_o])
        else:
            eo = 0.0
            J = J[:3]
        if ep < tol and eo < tol:
            return IKResult(q, ep, eo, it, True)
        JJt = J @ J.T + damping**2 * np.eye(J.shape[0])
        J_pinv = J.T @ np.linalg.solve(JJt, np.eye(J.shape[0]))
        null = np.eye(chain.n) - J_pinv @ J
        # the pull stops near the solution so that it cannot hold the error off zero
        pull = centering if ep + eo > 1e-6 else 0.0
        dq = J_pinv @ e + pull * null @ ((mid - q) / half**2 * 0.1)
        step = np.linalg.norm(dq)
        if step > 0.2:
            dq *= 0.2 / step
        q = np.clip(q + dq, chain.lower, chain.upper)
    return IKResult(q, ep, eo, max_iter, False)
