"""Errors of turning a log into frames (all exit 2: bad input)."""

from __future__ import annotations

from hri_tools.errors import InputError


class FramesError(InputError):
    """A log cannot give frames as asked; ``.path`` (the log), ``.topic`` and ``.frame``
    (a TF frame) name what is wrong, when known."""

    def __init__(self, message: str, *, path: object = None, topic: str | None = None,
                 frame: str | None = None) -> None:
        super().__init__(message)
        self.path = path
        self.topic = topic
        self.frame = frame
