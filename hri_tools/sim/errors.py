"""Errors of the simulator."""

from __future__ import annotations

from hri_tools.errors import HriError, InputError


class SimError(HriError):
    """The simulation could not run (the physics engine failed, a body is missing)."""


class ScenarioError(InputError):
    """A scenario name, file or field is invalid (exit 2)."""


class CommandError(InputError):
    """A velocity command has the wrong shape or is not finite."""
