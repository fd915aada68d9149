"""Errors of the log package: each names the file, topic or field at fault."""

from __future__ import annotations

from hri_tools.errors import CheckFailedError, InputError


class LogError(InputError):
    """A log cannot be read or written as asked (exit 2)."""


class LogFormatError(LogError):
    """The file is not a valid MCAP log: not MCAP, truncated, corrupt chunk, no summary."""


class LogTopicError(LogError):
    """A topic is missing, has an unexpected type or encoding, or lacks its camera_info."""


class LogWriteError(LogError):
    """A value handed to :class:`~hri_tools.logs.writer.LogWriter` is invalid."""


class ConvertError(LogError):
    """A bag cannot be converted (unreadable, unsupported type or encoding, bad --map)."""


class DoctorFailedError(CheckFailedError):
    """At least one ``hri doctor`` check failed (exit 1)."""


class RecordingInterrupted(KeyboardInterrupt):
    """SIGINT/SIGTERM arrived while recording; the log was finished and renamed first."""

    def __init__(self, signum: int, path: str) -> None:
        super().__init__(f"recording interrupted by signal {signum}; log finished: {path}")
        self.signum = signum
        self.path = path
