"""The replayed task: ``--task``, the one the log recorded (metadata ``task``), the
configuration's ``task`` section, or the regulation at the start pose.

Which one (:func:`resolve_task`, which also says where it came from): ``--task auto``
(the default) takes the configuration's ``task`` section when it sets a type (the
user's explicit choice), else the task the log recorded (``hri record``), else the
regulation at the start pose. ``--task from-log`` takes the log's task and refuses a
log that records none (no silent substitute). ``--task TYPE`` replays that type,
described by the configuration's section when it is of that type, else by the log's,
else by our defaults.

p_0 is the end effector's position at the replay's first configuration, so a
regulation holds the start pose (Exp. 1) and a circle starts where the robot is.
Defaults for a task nobody describes (ours, stated in docs/replay.md):
waypoints, the 0.2 m × 0.2 m square of Exp. 2 in the y-z plane starting at p_0;
circle, radius 0.1 m in the y-z plane (normal x), period 10 s, starting at p_0.
"""

from __future__ import annotations

import json
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from hri_tools.config import TaskConfig
from hri_tools.control import Circle, Reference, Regulation, Terms, Waypoints
from hri_tools.errors import InputError

Array = NDArray[np.float64]
TASKS = ("auto", "from-log", "regulation", "waypoints", "circle")
#: where the replayed task came from (metrics ``task_source``)
TASK_SOURCES = ("option", "config", "log", "default")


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


def configured_task(task: TaskConfig) -> dict[str, Any] | None:
    """The task dict of a configuration's ``task`` section (None when its type is unset);
    points in the base frame (m)."""
    if not task.type:
        return None
    out: dict[str, Any] = {
        "type": task.type, "avoidance": list(task.avoidance),
        "control": task.control or ("position" if task.type == "waypoints" else "pose")}
    if task.type == "waypoints":
        out.update(waypoints=[list(w) for w in task.waypoints], tolerance=task.tolerance,
                   hold=task.hold)
    if task.type == "circle":
        c = task.circle
        out["circle"] = {"center": list(c.center), "radius": c.radius,
                         "normal": list(c.normal), "period": c.period}
    if task.type != "regulation":
        out["switch_on_obstacle"] = task.switch_on_obstacle
    return out


class ResolvedTask(NamedTuple):
    """The task dict and where it came from (one of :data:`TASK_SOURCES`)."""

    task: dict[str, Any]
    source: str


def resolve_task(choice: str, metadata: dict[str, str], source: str,
                 p0: Array, configured: TaskConfig | None = None) -> ResolvedTask:
    """The task for ``--task choice`` and its source (the module docstring gives the
    order); ``source``: the log's path (for errors); ``p0``: the end effector's start
    position (m, base frame); ``configured``: the configuration's ``task`` section."""
    if choice not in TASKS:
        raise TaskError(f"--task: {choice!r} is not one of {', '.join(TASKS)}")
    logged = logged_task(metadata, source)
    mine = configured_task(configured) if configured is not None else None
    if choice == "auto":
        if mine is not None:
            return ResolvedTask(mine, "config")
        if logged is not None:
            return ResolvedTask(logged, "log")
        return ResolvedTask(default_task("regulation", p0), "default")
    if choice == "from-log":
        if logged is None:
            raise TaskError(f"{source}: --task from-log: the log records no task (metadata "
                            "'task'); give --task TYPE or a task: section in --config")
        return ResolvedTask(logged, "log")
    if mine is not None and mine["type"] == choice:
        return ResolvedTask(mine, "config")
    if logged is not None and logged["type"] == choice:
        return ResolvedTask(logged, "log")
    return ResolvedTask(default_task(choice, p0), "option")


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
