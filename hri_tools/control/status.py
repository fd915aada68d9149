"""Per-cycle status codes, in the spirit of MoveIt Servo's status codes.

A cycle's status is a set of flags (:class:`Status`), so that a slowdown or a
stop can be explained after the fact: e.g. ``EE_OBSTACLE | REGULATING |
VELOCITY_SCALED``. :func:`primary` picks the most severe one for display.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable


class Status(enum.IntFlag):
    """What happened in one control cycle (0 = nothing to report); see :data:`MEANING`."""

    OK = 0
    NEAR_JOINT_LIMIT = 1
    LINK_OBSTACLE = 2
    EE_OBSTACLE = 4
    REGULATING = 8
    DIRECTION_CHANGED = 16
    VELOCITY_SCALED = 32
    JOINT_BOUND = 64
    WAYPOINT_REACHED = 128
    SINGULAR_STOP = 256
    INVALID_VALUE = 512


MEANING: dict[Status, str] = {
    Status.NEAR_JOINT_LIMIT: "a joint is within the near-limit margin of a position limit",
    Status.LINK_OBSTACLE: "an obstacle point is within η_lim of a link: the null-space "
                          "repulsion acts",
    Status.EE_OBSTACLE: "an obstacle point is within ρ of the end effector",
    Status.REGULATING: "trajectory tracking suspended: regulating the current reference (§3.4)",
    Status.DIRECTION_CHANGED: "Algorithm I turned the end-effector repulsion (β < π/2)",
    Status.VELOCITY_SCALED: "the whole u was scaled down to the joint velocity limits",
    Status.JOINT_BOUND: "the whole u was scaled down so that no joint passes a position limit",
    Status.WAYPOINT_REACHED: "the reference switched to the next waypoint",
    Status.SINGULAR_STOP: "manipulability below the threshold: u = 0, latched (end of §3.3.6)",
    Status.INVALID_VALUE: "a NaN or infinite value: u = 0, latched",
}


STOPPED = Status.SINGULAR_STOP | Status.INVALID_VALUE

# most severe first
_SEVERITY = (Status.INVALID_VALUE, Status.SINGULAR_STOP, Status.JOINT_BOUND,
             Status.VELOCITY_SCALED, Status.REGULATING, Status.EE_OBSTACLE,
             Status.DIRECTION_CHANGED, Status.LINK_OBSTACLE, Status.NEAR_JOINT_LIMIT,
             Status.WAYPOINT_REACHED)

FLAGS: tuple[Status, ...] = tuple(s for s in Status if s != Status.OK)


def names(status: int) -> list[str]:
    """Lower-case names of the flags set in ``status`` (``["ok"]`` when none)."""
    s = Status(status)
    out = [f.name.lower() for f in FLAGS if f & s and f.name]
    return out or ["ok"]


def primary(status: int) -> Status:
    """The most severe flag set in ``status`` (``Status.OK`` when none)."""
    s = Status(status)
    for f in _SEVERITY:
        if f & s:
            return f
    return Status.OK


def is_stopped(status: int) -> bool:
    """True if the cycle stopped the robot (singular stop or invalid value)."""
    return bool(Status(status) & STOPPED)


def count(statuses: Iterable[int]) -> dict[str, int]:
    """Number of cycles with each flag set, plus ``ok`` for cycles with none."""
    out = {"ok": 0} | {f.name.lower(): 0 for f in FLAGS if f.name}
    for st in statuses:
        s = Status(int(st))
        if s == Status.OK:
            out["ok"] += 1
        for f in FLAGS:
            if f & s and f.name:
                out[f.name.lower()] += 1
    return out
