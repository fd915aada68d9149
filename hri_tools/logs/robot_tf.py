"""The robot as ``robot_state_publisher`` publishes it: ``/robot_description`` and its TF tree.

Each URDF link is a TF frame under its URDF parent: the pose of a joint's child in
its parent is the joint origin times the joint motion, taken from the model's tree
FK, (2.9)-(2.11) (``RobotModel.link_pose_array``: T_child = T_parent · origin ·
motion, so origin · motion = T_parent⁻¹ · T_child). Fixed joints go on
``/tf_static`` once, movable ones on ``/tf``. A ``prefix`` (``"avoidance/"``) names
the frames of one of several robots in one file (Foxglove's URDF layer "frame
prefix", ROS's tf_prefix).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from hri_tools.logs import schemas as sch
from hri_tools.robot.urdf import read_urdf_text

if TYPE_CHECKING:  # the model (numba kernels) loads only where a robot is written
    from hri_tools.robot import RobotModel

Array = NDArray[np.float64]
_MESH = re.compile(r'(<mesh\b[^>]*?\bfilename\s*=\s*)(["\'])([^"\']*)\2')


class RobotFrames(NamedTuple):
    """The TF edges of a robot: ``static`` (parent, child, T) of its fixed joints,
    ``moving`` (parent, child) of its movable joints, frames prefixed."""

    static: list[tuple[str, str, Array]]
    moving: tuple[tuple[str, str], ...]


def robot_frames(model: RobotModel, prefix: str = "") -> RobotFrames:
    """Every joint of ``model`` as a TF edge, frames named ``prefix + link``."""
    static = [(prefix + j.parent, prefix + j.child, np.array(j.origin, dtype=float))
              for j in model.description.joints if not j.movable]
    moving = tuple((prefix + j.parent, prefix + j.child)
                   for j in model.description.joints if j.movable)
    return RobotFrames(static, moving)


def moving_transforms(model: RobotModel, q: Array) -> Array:
    """(M, J, 4, 4) pose of each movable joint's child in its parent (origin · motion)
    at each configuration of ``q`` (M, n) (rad or m, model joint order), in the order
    of :attr:`RobotFrames.moving`."""
    q = np.asarray(q, dtype=float).reshape(-1, model.n)
    index = {name: i for i, name in enumerate(model.tree_links)}
    joints = [j for j in model.description.joints if j.movable]
    pi = np.array([index[j.parent] for j in joints], dtype=np.intp)
    ci = np.array([index[j.child] for j in joints], dtype=np.intp)
    poses = np.empty((len(q), len(model.tree_links), 4, 4))
    for k, qk in enumerate(q):
        poses[k] = model.link_pose_array(qk)
    Tp, Tc = poses[:, pi], poses[:, ci]
    Rp, pp = Tp[..., :3, :3], Tp[..., :3, 3]
    Rc, pc = Tc[..., :3, :3], Tc[..., :3, 3]
    out = np.zeros((len(q), len(joints), 4, 4))
    out[..., :3, :3] = np.einsum("mjki,mjkl->mjil", Rp, Rc)  # R_p^T R_c
    out[..., :3, 3] = np.einsum("mjki,mjk->mji", Rp, pc - pp)  # R_p^T (p_c - p_p)
    out[..., 3, 3] = 1.0
    return out


def robot_description(model: RobotModel) -> str:
    """The URDF text of ``model`` as ``/robot_description`` carries it: the file's text,
    with each ``<mesh filename>`` that names a file beside the URDF (a relative path,
    or ``package://P`` with P under the URDF's folder, as pybullet resolves it) made
    an absolute ``file://`` URI, so that a viewer reading the topic finds the meshes
    without a package path; other URIs are kept as they are."""
    path = Path(model.description.source)
    text = read_urdf_text(path)
    base = path.resolve().parent

    def absolute(m: re.Match[str]) -> str:
        name = m.group(3)
        if name.startswith("package://"):
            target = base / name[len("package://"):]
            if not target.is_file():
                return m.group(0)
        elif "://" in name:
            return m.group(0)
        else:
            target = Path(name) if Path(name).is_absolute() else base / name
        return f"{m.group(1)}{m.group(2)}{target.as_uri()}{m.group(2)}"

    return _MESH.sub(absolute, text)


class RobotWrites:
    """The robot's messages of :class:`~hri_tools.logs.writer.LogWriter` (a mixin: its
    ``write_string``, ``write_tf`` and ``write_joint_state`` do the writing)."""

    write_string: Callable[..., None]
    write_tf: Callable[..., None]
    write_joint_state: Callable[..., None]

    def write_robot(self, stamp_ns: int, model: Any, *, prefix: str = "",
                    extra_static: Sequence[tuple[str, str, np.ndarray]] = (),
                    description_topic: str | None = sch.ROBOT_DESCRIPTION_TOPIC,
                    log_time_ns: int | None = None) -> None:
        """The robot as robot_state_publisher publishes it, once: its URDF on
        ``description_topic`` (latched; None: not written) and its fixed joints on
        ``/tf_static`` (with ``extra_static`` edges), frames ``prefix + link``
        (:mod:`hri_tools.logs.robot_tf`); ``model`` a ``RobotModel``."""
        if description_topic is not None:
            self.write_string(description_topic, stamp_ns, robot_description(model),
                              latched=True, log_time_ns=log_time_ns)
        edges = [*robot_frames(model, prefix).static, *extra_static]
        if edges:
            self.write_tf(stamp_ns, edges, static=True, log_time_ns=log_time_ns)

    def write_robot_state(self, stamp_ns: int, model: Any, q: Any, *, prefix: str = "",
                          extra: Sequence[tuple[str, str, np.ndarray]] = (),
                          topic: str = sch.JOINT_STATES_TOPIC,
                          log_time_ns: int | None = None) -> None:
        """One robot state: ``/joint_states`` (positions ``q``, rad or m, the model's
        joint order) and one ``/tf`` message with its movable joints (each link under
        its URDF parent, frames ``prefix + link``) and the ``extra`` edges."""
        q = np.asarray(q, dtype=float).ravel()
        self.write_joint_state(stamp_ns, model.joint_names, q, log_time_ns=log_time_ns,
                               topic=topic)
        frames = robot_frames(model, prefix).moving
        edges = list(extra)
        if frames:
            T = moving_transforms(model, q[None])[0]
            edges += [(p, c, T[i]) for i, (p, c) in enumerate(frames)]
        if edges:
            self.write_tf(stamp_ns, edges, log_time_ns=log_time_ns)
