"""Errors of robot removal."""

from __future__ import annotations

from hri_tools.errors import InputError


class FilterError(InputError):
    """A filter method, parameter, segment or label image that cannot be used."""
