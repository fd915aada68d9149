"""Errors of the sensing layer."""

from __future__ import annotations

from hri_tools.errors import InputError


class SensingError(InputError):
    """A depth image, camera model or extrinsic transform that cannot be used."""
