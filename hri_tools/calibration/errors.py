"""Errors of the remote calibration (§4.1): each names the file, field or reason."""

from __future__ import annotations

from hri_tools.errors import InputError


class CalibrationError(InputError):
    """Base of every calibration input error (CLI exit 2)."""


class ObservationError(CalibrationError):
    """An observations file or array is unreadable, incomplete or inconsistent."""


class DegenerateGeometryError(CalibrationError):
    """Too few usable observations, or target positions (nearly) collinear."""


class DetectionError(CalibrationError):
    """The target was never detected, or an image cannot be used at all."""


class ExtrinsicsError(CalibrationError):
    """An extrinsics file is unreadable or inconsistent."""
