"""Exception hierarchy shared by every package.

The CLI maps :class:`InputError` to exit code 2 and :class:`CheckFailedError` to exit
code 1, printing the message as one line. Each subpackage derives its own
classes from these (``RobotError``, ``LogError``, ...).
"""

from __future__ import annotations


class HriError(Exception):
    """Base of every error raised on purpose by ``hri_tools``."""


class InputError(HriError):
    """Bad input from the user: a file, a topic, a field, an argument (exit 2)."""


class CheckFailedError(HriError):
    """A check ran and failed (exit 1)."""
