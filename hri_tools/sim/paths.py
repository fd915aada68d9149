"""Time-parametrised paths p(t) for obstacles and the operator.

Three kinds, each built from a YAML mapping by :func:`path_from_dict`:

- ``static``: ``{type: static, position: [x, y, z]}``;
- ``keyframes``: ``{type: keyframes, times: [...], points: [[...], ...],
  repeat: hold|loop|pingpong}``, piecewise linear between the points, holding
  the ends (``hold``, default), starting over (``loop``) or running back and forth (``pingpong``);
- ``oscillate``: ``{type: oscillate, center, amplitude: [ax, ay, az], period, phase}``,
  ``p(t) = center + amplitude · sin(2π t / period + phase)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.sim._fields import num, vec
from hri_tools.sim.errors import ScenarioError

Array = NDArray[np.float64]


class Path:
    """A point moving with time."""

    kind = "path"

    def position(self, t: float) -> Array:
        """Position (3,) at time ``t`` (s)."""
        raise NotImplementedError

    def velocity(self, t: float, h: float = 1e-4) -> Array:
        """Velocity (3,) by central difference."""
        return (self.position(t + h) - self.position(t - h)) / (2 * h)


@dataclass(frozen=True)
class StaticPath(Path):
    """A point that does not move."""

    point: Array
    kind = "static"

    def position(self, t: float) -> Array:
        """The fixed point."""
        return self.point.copy()


@dataclass(frozen=True)
class KeyframePath(Path):
    """Piecewise-linear interpolation of ``points`` at increasing ``times``."""

    times: Array
    points: Array
    repeat: str = "hold"
    kind = "keyframes"

    def _local(self, t: float) -> float:
        t0, t1 = float(self.times[0]), float(self.times[-1])
        span = t1 - t0
        if self.repeat == "hold" or span <= 0:
            return t
        s = (t - t0) % (2 * span if self.repeat == "pingpong" else span)
        if self.repeat == "pingpong" and s > span:
            s = 2 * span - s
        return t0 + s

    def position(self, t: float) -> Array:
        """Linear interpolation, ends held (or repeated)."""
        tl = self._local(t)
        return np.array([np.interp(tl, self.times, self.points[:, i]) for i in range(3)])


@dataclass(frozen=True)
class OscillatePath(Path):
    """``center + amplitude sin(2π t / period + phase)``."""

    center: Array
    amplitude: Array
    period: float
    phase: float = 0.0
    kind = "oscillate"

    def position(self, t: float) -> Array:
        """The sinusoid at ``t``."""
        return self.center + self.amplitude * np.sin(2 * np.pi * t / self.period + self.phase)


def path_from_dict(d: Any, where: str) -> Path:
    """Build a path from its YAML mapping; errors name ``where`` and the field."""
    if not isinstance(d, dict):
        raise ScenarioError(f"{where}: expected a mapping with a 'type', got {d!r}")
    kind = d.get("type")
    known = {"static": {"type", "position"},
             "keyframes": {"type", "times", "points", "repeat"},
             "oscillate": {"type", "center", "amplitude", "period", "phase"}}
    if kind not in known:
        raise ScenarioError(f"{where}.type: {kind!r} is not one of {', '.join(known)}")
    extra = sorted(set(d) - known[kind])
    if extra:
        raise ScenarioError(f"{where}.{extra[0]}: unknown key for a {kind} path")
    if kind == "static":
        return StaticPath(vec(d.get("position"), f"{where}.position"))
    if kind == "oscillate":
        return OscillatePath(vec(d.get("center"), f"{where}.center"),
                             vec(d.get("amplitude"), f"{where}.amplitude"),
                             num(d.get("period"), f"{where}.period", positive=True),
                             num(d.get("phase", 0.0), f"{where}.phase"))
    times = d.get("times")
    points = d.get("points")
    if not isinstance(times, list) or not times:
        raise ScenarioError(f"{where}.times: expected a non-empty list of numbers")
    tarr = np.array([num(v, f"{where}.times[{i}]") for i, v in enumerate(times)])
    if np.any(np.diff(tarr) <= 0):
        raise ScenarioError(f"{where}.times: must be strictly increasing")
    if not isinstance(points, list) or len(points) != len(times):
        raise ScenarioError(f"{where}.points: expected {len(times)} points, one per time")
    parr = np.array([vec(v, f"{where}.points[{i}]") for i, v in enumerate(points)])
    repeat = d.get("repeat", "hold")
    if repeat not in ("hold", "loop", "pingpong"):
        raise ScenarioError(f"{where}.repeat: {repeat!r} is not one of hold, loop, pingpong")
    return KeyframePath(tarr, parr, repeat)
