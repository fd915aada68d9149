"""Errors of the robot model."""

from __future__ import annotations

from hri_tools.errors import InputError


class RobotError(InputError):
    """A URDF, chain, link or joint request that cannot be honoured."""
