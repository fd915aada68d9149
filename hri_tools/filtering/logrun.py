"""Robot removal over a log's frames (from :mod:`hri_tools.frames`: joint state and T_bd
per frame, or the reason it is skipped); skipped frames pass through unfiltered."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, fields

from hri_tools.filtering.pipeline import FilterResult, RobotFilter
from hri_tools.frames.source import Frame
from hri_tools.geometry.camera import PinholeCamera


@dataclass(frozen=True)
class LogFrame(Frame):
    """A :class:`~hri_tools.frames.source.Frame` with its filter ``result`` (None when
    skipped) and ``seconds``: depth → cloud → removal → crop."""

    result: FilterResult | None = None
    seconds: float = float("nan")


def _with(fr: Frame, result: FilterResult | None, seconds: float) -> LogFrame:
    base = {f.name: getattr(fr, f.name) for f in fields(Frame)}
    return LogFrame(**base, result=result, seconds=seconds)


def filter_frames(frames: Iterable[Frame], filt: RobotFilter, camera: PinholeCamera,
                  reuse: bool = False,
                  progress: Callable[[LogFrame], None] | None = None) -> Iterator[LogFrame]:
    """Filter each usable frame; ``reuse`` overwrites one result's buffers (consume each
    frame before asking for the next). The first usable frame is run once untimed
    first (loading the compiled kernels)."""
    prev: FilterResult | None = None
    for fr in frames:
        out = _with(fr, None, float("nan"))
        if not fr.skipped:
            assert fr.q is not None and fr.T_bd is not None
            if prev is None:
                filt(fr.depth, camera, fr.T_bd, fr.q)
            t0 = time.perf_counter()
            res = filt(fr.depth, camera, fr.T_bd, fr.q, out=prev if reuse else None)
            dt = time.perf_counter() - t0
            prev = res
            out = _with(fr, res, dt)
        if progress is not None:
            progress(out)
        yield out


