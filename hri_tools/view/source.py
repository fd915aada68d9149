"""Which log ``hri view LOG|DIR`` serves.

A file is served as it is. A folder is an output folder of ``hri replay``: its
``replay.mcap``; else the one log it holds (``*.mcap`` in it, or
``*/replay.mcap`` one level down, the layout of ``hri replay A B -o DIR``).
A folder with several logs is refused with their names (the live view serves
one log: two logs' ``/tf`` trees and clocks would mix in one Foxglove scene).
"""

from __future__ import annotations

from pathlib import Path

from hri_tools.errors import InputError

REPLAY_LOG = "replay.mcap"


class ViewSourceError(InputError):
    """``LOG|DIR`` names no log, or a folder with several."""

    def __init__(self, message: str, *, path: Path) -> None:
        super().__init__(message)
        self.path = path


def resolve_log(path: str | Path) -> Path:
    """The log to serve for ``path`` (a log file, or a folder: see the module docstring)."""
    p = Path(path)
    if p.is_file():
        return p
    if not p.is_dir():
        raise ViewSourceError(f"{p}: no such file or folder", path=p)
    if (p / REPLAY_LOG).is_file():
        return p / REPLAY_LOG
    found = sorted({*p.glob("*.mcap"), *p.glob(f"*/{REPLAY_LOG}")})
    if len(found) == 1:
        return found[0]
    if not found:
        raise ViewSourceError(f"{p}: no {REPLAY_LOG} and no *.mcap in this folder (nor "
                              f"*/{REPLAY_LOG} in its subfolders)", path=p)
    names = ", ".join(str(f.relative_to(p)) for f in found[:6])
    more = f" and {len(found) - 6} more" if len(found) > 6 else ""
    raise ViewSourceError(f"{p}: {len(found)} logs ({names}{more}): name the one to serve",
                          path=p)
