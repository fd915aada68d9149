"""The replayed task: the one the log recorded (metadata ``task``), or another.

p_0 is the end effector's position at the replay's first configuration, so a
regulation holds the start pose (Exp. 1) and a circle starts where the robot is.
Defaults for a task the log does not describe (ours, stated in docs/replay.md):
waypoints, the 0.2 m × 0.2 m square of Exp. 2 in the y-z plane starting at p_0;
circle, radius 0.1 m in the y-z plane (normal x), period 10 s, starting at p_0.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.control import Circle, Reference, Regulation, Terms, Waypoints
from hri_tools.errors import InputError

Array = NDArray[np.float64]
TASKS = ("from-log", "regulation", "waypoints", "circle")


class TaskError(InputError):
    """The task cannot be built (unknown name, missing or malformed description)."""


def logged_task(metadata: dict[str, str], source: str) -> dict[str, Any] | None:
    """The task dict recorded in the log's ``hri`` metadata, or None."""
    text = metadata.get("task")
    if not text:
        return None
    try:
        task = json.loads(text)
    except json.JSONDecodeError:
        raise TaskError(f"{source}: metadata 'task' is not JSON") from None
    if not isinstance(task, dict) or "type" not in task:
        raise TaskError(f"{source}: metadata 'task' has no 'type'")
    return task


def default_task(kind: str, p0: Array) -> dict[str, Any]:
    """A task of ``kind`` around p_0 (see the module docstring)."""
    if kind == "regulation":
        return {"type": "regulation", "control": "pose", "avoidance": ["links", "ee"]}
    if kind == "waypoints":
        d = np.array([[0, 0, 0], [0, -0.2, 0], [0, -0.2, -0.2], [0, 0, -0.2]])
        return {"type": "waypoints", "control": "position", "tolerance": 0.005,
                "waypoints": (p0 + d).tolist(), "avoidance": ["links", "ee"]}
    if kind == "circle":
        return {"type": "circle", "control": "pose", "switch_on_obstacle": True,
                "circle": {"center": (p0 - [0, 0.1, 0]).tolist(), "radius": 0.1,
                           "normal": [1.0, 0.0, 0.0], "period": 10.0},
                "avoidance": ["links", "ee"]}
    raise TaskError(f"--task: {kind!r} is not one of {', '.join(TASKS)}")


def resolve_task(choice: str, metadata: dict[str, str], source: str,
                 p0: Array) -> dict[str, Any]:
    """The task dict for ``--task choice`` ("from-log" takes the log's)."""
    if choice not in TASKS:
        raise TaskError(f"--task: {choice!r} is not one of {', '.join(TASKS)}")
    logged = logged_task(metadata, source)
    if choice == "from-log":
        if logged is None:
            raise TaskError(f"{source}: the log records no task (metadata 'task'); give "
                            "--task regulation|waypoints|circle")
        return logged
    if logged is not None and logged["type"] == choice:
        return logged
    return default_task(choice, p0)


def reference(task: dict[str, Any], p0: Array) -> Reference:
    """The controller's reference for a task dict (§3.4, §4 of the method spec)."""
    kind = task["type"]
    try:
        if kind == "regulation":
            return Regulation(p0)
        if kind == "waypoints":
            return Waypoints(np.array(task["waypoints"], dtype=float),
                             float(task.get("tolerance", 0.005)),
                             hold=float(task.get("hold", 0.0)))
        if kind == "circle":
            c = task["circle"]
            center = np.array(c["center"], dtype=float)
            return Circle(center, float(c["radius"]), c["normal"], float(c["period"]),
                          axis=p0 - center)
    except (KeyError, TypeError, ValueError) as exc:
        raise TaskError(f"task {kind!r}: malformed description ({exc})") from None
    raise TaskError(f"task type {kind!r} is not one of regulation, waypoints, circle")


def terms(task: dict[str, Any], avoidance: bool) -> Terms:
    """Which controller terms act: the task's avoidance list (links, ee), none with
    ``avoidance`` False; the §3.4 switch as the task says, in both cases."""
    av = task.get("avoidance", ["links", "ee"]) if avoidance else []
    return Terms(link_repulsion="links" in av, ee_repulsion="ee" in av,
                 direction_change="ee" in av,
                 task_switch=bool(task.get("switch_on_obstacle", False)))
