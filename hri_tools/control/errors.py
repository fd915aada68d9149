"""Errors of the controller."""

from __future__ import annotations

from hri_tools.errors import CheckFailedError, HriError, InputError


class ControlError(HriError):
    """Base of the controller's errors."""


class ControlInputError(ControlError, InputError):
    """A controller input or parameter that cannot be used (wrong shape, bad value)."""


class InvalidValueError(ControlError, CheckFailedError):
    """A NaN or infinite value appeared in a control cycle (names the quantity)."""
