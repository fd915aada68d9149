"""The robot's joints in a log: their order in the JointState name list (written once),
sanity of the logged values, and the state at a given time.

A joint state at a frame's stamp is interpolated linearly in joint space from the
samples around it (:mod:`hri_tools.logs.interpolate`), never extrapolated.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from hri_tools.frames.errors import FramesError
from hri_tools.frames.topics import require_topic
from hri_tools.logs import schemas
from hri_tools.logs.frames import JOINT_MARGIN_NS
from hri_tools.robot.limits import insane_joints

if TYPE_CHECKING:
    from hri_tools.logs import LogReader
    from hri_tools.robot import RobotModel

Array = NDArray[np.float64]
__all__ = [
    "JointSpan",
    "JointState",
    "check_joint_values",
    "columns",
    "joint_order",
    "joint_span",
    "state_at",
]


def columns(names: Sequence[str], model: RobotModel, *,
            required: bool | Collection[str] = True, why: str = "to place the robot's shapes",
            path: object = None, topic: str | None = None) -> NDArray[np.intp]:
    """Column in ``names`` (a JointState's name list) of each of the model's joints, in
    model order; −1 for a joint that is absent and not required. ``required``: True,
    every joint; False, none; a collection, those joints (e.g. the ones that move a
    link). A required joint absent: :class:`FramesError` naming the missing ones,
    ``.path`` (the log) and ``.topic``, and ``why`` they are needed."""
    col = {n: i for i, n in enumerate(names)}
    need = model.joint_names if required is True else () if required is False else required
    missing = [n for n in need if n not in col]
    if missing:
        where = ": ".join(str(x) for x in (path, topic) if x is not None) or "joint states"
        raise FramesError(f"{where} lacks joints {', '.join(missing)} (needed {why})",
                          path=path, topic=topic)
    return np.array([col.get(n, -1) for n in model.joint_names], dtype=np.intp)


def joint_order(reader: LogReader, model: RobotModel,
                topic: str = schemas.JOINT_STATES_TOPIC) -> NDArray[np.intp]:
    """Positions of the model's joints in the name list of ``topic``'s first message."""
    require_topic(reader, topic, schemas.JOINT_STATE, "--joints-topic")
    for _, msg in reader.decoded(topic):
        return columns(list(msg.names), model, path=reader.path, topic=topic)
    raise FramesError(f"{reader.path}: {topic} has no messages", path=reader.path, topic=topic)


def check_joint_values(reader: LogReader, model: RobotModel, q: Array, stamp_ns: int,
                       topic: str = schemas.JOINT_STATES_TOPIC, when: str = "") -> None:
    """Refuse a logged configuration ``q`` (model order; rad or m) that lies beyond a sane
    bound of the URDF limits (:func:`hri_tools.robot.limits.sane_bounds`): such a
    value is not a reading of this robot, and using it would be silently wrong."""
    bad = insane_joints(model.joint_names, q, model.lower, model.upper)
    if bad:
        v = bad[0]
        at = when or f"at stamp {stamp_ns} ns"
        raise FramesError(f"{reader.path}: {topic}: joint {v.joint} = {v.value:.6g} {at} is "
                          f"beyond the URDF limits (accepted up to {v.bound:.6g}): not a "
                          "reading of this robot", path=reader.path, topic=topic)


class JointSpan(NamedTuple):
    """The first and last header stamps (ns) of a joint-state topic."""

    first_ns: int
    last_ns: int


def joint_span(reader: LogReader, model: RobotModel,
               topic: str = schemas.JOINT_STATES_TOPIC) -> JointSpan:
    """First and last stamps of ``topic``; its first message must name every joint."""
    require_topic(reader, topic, schemas.JOINT_STATE, "--joints-topic")
    first = next(iter(reader.decoded(topic)), None)
    if first is None:
        raise FramesError(f"{reader.path}: {topic} has no messages", path=reader.path,
                          topic=topic)
    columns(list(first[1].names), model, path=reader.path, topic=topic)
    first_ns = int(first[1].stamp_ns)
    last = reader.last_stamp(topic)
    return JointSpan(first_ns, first_ns if last is None else int(last))


class JointState(NamedTuple):
    """A configuration ``q`` (model order; rad or m) and its rates ``qd`` (zeros when the
    log has no velocities)."""

    q: Array
    qd: Array


def state_at(reader: LogReader, model: RobotModel, t_ns: int, tolerance_ns: int,
             topic: str = schemas.JOINT_STATES_TOPIC, *, when: str = "") -> JointState | None:
    """The joint state at ``t_ns`` (ns; interpolated; values checked, an error saying
    ``when``, e.g. "at the start"; "": the stamp), None when no sample lies within
    ``tolerance_ns`` on both sides. Reads the messages logged within a second of
    ``t_ns`` (the chunks there only); the whole topic when they do not bracket it."""
    margin = tolerance_ns + JOINT_MARGIN_NS
    near = reader.joint_states(topic, t_ns - margin, t_ns + margin)
    match = near.at(t_ns, tolerance_ns)
    if not match.matched:
        near = reader.joint_states(topic)
        match = near.at(t_ns, tolerance_ns)
    if not match.matched or match.position is None:
        return None
    order = columns(near.names, model, path=reader.path, topic=topic)
    q = np.asarray(match.position, float)[order]
    check_joint_values(reader, model, q, t_ns, topic, when=when)
    qd = np.asarray(match.velocity, float)[order] if match.velocity is not None \
        else np.zeros(model.n)
    return JointState(q, qd)
