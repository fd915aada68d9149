"""Fixtures of the controller tests: the left chain and a start configuration at p_0."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.config import ControllerConfig
from hri_tools.robot import RobotModel
from hri_tools.robot.ik import solve_ik

P0 = np.array([0.816, 0.656, 1.337])


@pytest.fixture(scope="session")
def chain(robot: RobotModel):
    """The controlled chain: waist + left arm (n = 8)."""
    return robot.chain("arm_left")


@pytest.fixture(scope="session")
def segments(robot: RobotModel):
    """The robot's segments table (link radii)."""
    return robot.config.segments


@pytest.fixture(scope="session")
def q0(chain) -> np.ndarray:
    """A configuration with the EE at p_0, joints well inside their limits."""
    res = solve_ik(chain, P0, np.zeros(chain.n))
    assert res.converged
    return res.q


@pytest.fixture(scope="session")
def cfg() -> ControllerConfig:
    """§3.5's parameters."""
    return ControllerConfig()


def _integrate(controller, q, steps: int, dt: float, obstacles=None, t0: float = 0.0):
    """θ̇ = u (3.1) with u held over each step (exact for the kinematic plant)."""
    records = []
    q = np.array(q, dtype=float)
    for k in range(steps):
        pts = obstacles(t0 + k * dt) if callable(obstacles) else obstacles
        u, rec = controller.step(q, pts, t0 + k * dt, dt)
        records.append(rec)
        q = q + u * dt
    return q, records


@pytest.fixture(scope="session")
def integrate():
    """The kinematic plant θ̇ = u (3.1), integrated exactly for u held over a step."""
    return _integrate


@pytest.fixture(scope="session")
def p0() -> np.ndarray:
    """The dissertation's initial EE position p_0 (m)."""
    return P0.copy()
