"""Shared fixtures."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.robot import RobotModel, load_robot


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    """The bundled DIA10 stand-in."""
    return load_robot()


@pytest.fixture()
def rng() -> np.random.Generator:
    """A seeded generator (each test gets the same stream)."""
    return np.random.default_rng(20141)
