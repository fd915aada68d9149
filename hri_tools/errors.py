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


def short(value: object, limit: int = 60) -> str:
    """``repr(value)`` cut to about ``limit`` characters, for quoting a value in an error
    (a huge or deeply nested value never floods the message)."""
    import reprlib

    r = reprlib.Repr()
    r.maxstring = r.maxother = limit
    r.maxlist = r.maxtuple = r.maxdict = r.maxset = 6
    r.maxlevel = 3
    text = r.repr(value)
    return text if len(text) <= 2 * limit else text[: 2 * limit - 3] + "..."
