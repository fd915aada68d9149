"""Errors of the log package: each names the file, topic or field at fault."""

from __future__ import annotations

from hri_tools.errors import CheckFailedError, InputError


class LogError(InputError):
    """A log cannot be read or written as asked (exit 2)."""


class LogFormatError(LogError):
    """The file is not a valid MCAP log: not MCAP, truncated, corrupt chunk, no summary."""


class LogValueError(LogFormatError):
    """A value read from a log is not finite or out of range (see :mod:`validate`)."""

    def __init__(self, path: object, topic: str, field: str, detail: str,
                 log_time_ns: int | None = None) -> None:
        at = "" if log_time_ns is None else f" (message at log time {log_time_ns} ns)"
        super().__init__(f"{path}: topic {topic}: {field}: {detail}{at}")
        self.path = path
        self.topic = topic
        self.field = field
        self.log_time_ns = log_time_ns


class LogTopicError(LogError):
    """A topic is missing, has an unexpected type or encoding, or lacks its camera_info."""


class LogWriteError(LogError):
    """A value handed to :class:`~hri_tools.logs.writer.LogWriter` is invalid."""


class ConvertError(LogError):
    """A bag cannot be converted (unreadable, unsupported type or encoding, bad --map)."""


class DoctorFailedError(CheckFailedError):
    """At least one ``hri doctor`` check failed (exit 1)."""


class DoctorValueError(LogError):
    """``hri doctor`` failed the ``values`` check: the log holds values every other
    command refuses as bad input (exit 2, as they do)."""


class RecordingInterrupted(KeyboardInterrupt):
    """SIGINT/SIGTERM arrived while recording; the log was finished, kept as ``.partial``."""

    def __init__(self, signum: int, path: str) -> None:
        super().__init__(f"recording interrupted by signal {signum}; log finished as {path}")
        self.signum = signum
        self.path = path
