"""Robot removal over a log: extrinsics, joint states per frame, skipped frames.

Extrinsics (T_bd, the depth optical frame in ``base_link``) come, in this order of
preference, from a given matrix (the calibration file), the log's ``/tf_static``
(chained from ``base_link`` to the depth image's frame), or the log's
``/ground_truth/camera_pose`` (per frame, nearest stamp within the tolerance). With
none of them, :class:`FilterError` (never an identity fallback). A frame whose
joint state (interpolated to its stamp) or ground-truth pose is missing within the
tolerance is skipped, with the reason, not filtered with a guess.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hri_tools.filtering.errors import FilterError
from hri_tools.filtering.pipeline import FilterResult, RobotFilter
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import invert
from hri_tools.logs import DEFAULT_TOLERANCE_NS, LogReader, schemas
from hri_tools.robot import RobotModel

Array = NDArray[np.float64]
BASE_FRAME = "base_link"


@dataclass(frozen=True)
class Extrinsics:
    """Where T_bd comes from: one matrix, or a pose per stamp (ground truth)."""

    source: str  # "file", "tf_static" or "ground_truth"
    detail: str
    T_bd: Array | None = None
    stamps_ns: NDArray[np.int64] | None = None
    poses: Array | None = None
    tolerance_ns: int = DEFAULT_TOLERANCE_NS

    def at(self, stamp_ns: int) -> Array | None:
        """T_bd for a frame; None when no pose lies within the tolerance."""
        if self.T_bd is not None:
            return self.T_bd
        assert self.stamps_ns is not None and self.poses is not None
        if len(self.stamps_ns) == 0:
            return None
        i = int(np.searchsorted(self.stamps_ns, stamp_ns))
        best = None
        for j in (i - 1, i):
            if 0 <= j < len(self.stamps_ns):
                dt = abs(int(self.stamps_ns[j]) - stamp_ns)
                if dt <= self.tolerance_ns and (best is None or dt < best[0]):
                    best = (dt, j)
        return None if best is None else self.poses[best[1]]


def tf_chain(tf: dict[tuple[str, str], Array], parent: str, child: str) -> Array | None:
    """Pose of ``child`` in ``parent`` through a tree of transforms; None if unlinked."""
    edges: dict[str, list[tuple[str, Array]]] = {}
    for (p, c), T in tf.items():
        edges.setdefault(p, []).append((c, T))
        edges.setdefault(c, []).append((p, invert(T)))
    seen = {parent: np.eye(4)}
    queue = [parent]
    while queue:
        f = queue.pop(0)
        for g, T in edges.get(f, []):
            if g not in seen:
                seen[g] = seen[f] @ T
                queue.append(g)
    return seen.get(child)


def log_extrinsics(reader: LogReader, depth_frame: str = schemas.DEPTH_FRAME,
                   tolerance_ns: int = DEFAULT_TOLERANCE_NS) -> Extrinsics:
    """T_bd from the log: ``/tf_static``, else ``/ground_truth/camera_pose``."""
    T = tf_chain(reader.tf_static(), BASE_FRAME, depth_frame)
    if T is not None:
        return Extrinsics("tf_static", f"/tf_static {BASE_FRAME} → {depth_frame}", T_bd=T)
    if schemas.GT_CAMERA_POSE_TOPIC in reader.topics:
        series = reader.poses(schemas.GT_CAMERA_POSE_TOPIC)
        if len(series.stamps_ns):
            if series.frame_id not in ("", BASE_FRAME):
                raise FilterError(f"{reader.path}: {schemas.GT_CAMERA_POSE_TOPIC} is in frame "
                                  f"{series.frame_id!r}, expected {BASE_FRAME}")
            order = np.argsort(series.stamps_ns, kind="stable")
            return Extrinsics("ground_truth", schemas.GT_CAMERA_POSE_TOPIC,
                              stamps_ns=series.stamps_ns[order], poses=series.poses[order],
                              tolerance_ns=tolerance_ns)
    raise FilterError(f"{reader.path}: no extrinsics: no /tf_static from {BASE_FRAME} to "
                      f"{depth_frame} and no {schemas.GT_CAMERA_POSE_TOPIC}; give "
                      "--extrinsics FILE (from `hri calibrate`)")


def joint_order(reader: LogReader, model: RobotModel,
                topic: str = schemas.JOINT_STATES_TOPIC) -> NDArray[np.intp]:
    """Positions of the model's joints in the log's JointState name list."""
    reader.topic(topic, schemas.JOINT_STATE)
    for _, msg in reader.decoded(topic):
        names = list(msg.names)
        missing = [n for n in model.joint_names if n not in names]
        if missing:
            raise FilterError(f"{reader.path}: {topic} lacks joints {', '.join(missing)} "
                              f"(all {model.n} are needed to place the robot's shapes)")
        return np.array([names.index(n) for n in model.joint_names])
    raise FilterError(f"{reader.path}: {topic} has no messages")


def check_joint_values(reader: LogReader, model: RobotModel, q: NDArray[np.float64],
                       stamp_ns: int, topic: str = schemas.JOINT_STATES_TOPIC) -> None:
    """Refuse a logged configuration ``q`` (model order; rad or m) that lies beyond a sane
    bound of the URDF limits (:func:`hri_tools.robot.limits.sane_bounds`): such a
    value is not a reading of this robot, and filtering with it would be silently wrong."""
    from hri_tools.robot.limits import insane_joints

    bad = insane_joints(model.joint_names, q, model.lower, model.upper)
    if bad:
        v = bad[0]
        raise FilterError(f"{reader.path}: {topic}: joint {v.joint} = {v.value:.6g} at stamp "
                          f"{stamp_ns} ns is beyond the URDF limits (accepted up to "
                          f"{v.bound:.6g}): not a reading of this robot")


@dataclass(frozen=True)
class LogFrame:
    """One depth frame of a log, filtered or skipped (``skipped`` gives the reason)."""

    index: int
    stamp_ns: int
    log_time_ns: int
    depth_mm: NDArray[np.uint16]
    q: Array | None
    T_bd: Array | None
    skipped: str
    gt: NDArray[np.uint16] | None = None
    result: FilterResult | None = None
    seconds: float = float("nan")  # depth → cloud → removal → crop


class _Labels:
    """Ground-truth label images consumed in stamp order alongside the frames."""

    def __init__(self, reader: LogReader, start_ns: int | None, end_ns: int | None) -> None:
        self._it = iter(reader.labels(start_ns=start_ns, end_ns=end_ns)) \
            if schemas.GT_LABELS_TOPIC in reader.topics else iter(())
        self._next = next(self._it, None)

    def at(self, stamp_ns: int) -> NDArray[np.uint16] | None:
        while self._next is not None and self._next.stamp_ns < stamp_ns:
            self._next = next(self._it, None)
        if self._next is not None and self._next.stamp_ns == stamp_ns:
            return self._next.array
        return None


def log_frames(reader: LogReader, model: RobotModel, extrinsics: Extrinsics, *,
               topic: str = schemas.DEPTH_TOPIC, tolerance_ns: int = DEFAULT_TOLERANCE_NS,
               start_ns: int | None = None, end_ns: int | None = None,
               with_labels: bool = False) -> Iterator[LogFrame]:
    """Every depth frame with its joint configuration (model order) and T_bd, or the
    reason it cannot be filtered; ground-truth labels when asked and present."""
    order = joint_order(reader, model)
    labels = _Labels(reader, start_ns, end_ns) if with_labels else None
    for fr in reader.frames(topic, start_ns=start_ns, end_ns=end_ns, tolerance_ns=tolerance_ns):
        gt = labels.at(fr.stamp_ns) if labels is not None else None
        if not fr.matched:
            reason = fr.joints.reason if fr.joints is not None else "no joint state"
            yield LogFrame(fr.index, fr.stamp_ns, fr.log_time_ns, fr.depth_mm, None, None,
                           f"joint state: {reason}", gt)
            continue
        T = extrinsics.at(fr.stamp_ns)
        if T is None:
            yield LogFrame(fr.index, fr.stamp_ns, fr.log_time_ns, fr.depth_mm, None, None,
                           f"no {extrinsics.source} pose within {tolerance_ns / 1e6:g} ms", gt)
            continue
        assert fr.joints is not None and fr.joints.position is not None
        q = np.asarray(fr.joints.position, dtype=float)[order]
        check_joint_values(reader, model, q, fr.stamp_ns)
        yield LogFrame(fr.index, fr.stamp_ns, fr.log_time_ns, fr.depth_mm, q, T, "", gt)


def filter_frames(frames: Iterator[LogFrame], filt: RobotFilter, camera: PinholeCamera,
                  reuse: bool = False,
                  progress: Callable[[LogFrame], None] | None = None) -> Iterator[LogFrame]:
    """Filter each usable frame; ``reuse`` overwrites one result's buffers (consume each
    frame before asking for the next). The first usable frame is run once untimed
    first (loading the compiled kernels)."""
    prev: FilterResult | None = None
    for fr in frames:
        if not fr.skipped:
            assert fr.q is not None and fr.T_bd is not None
            if prev is None:
                filt(fr.depth_mm, camera, fr.T_bd, fr.q)
            t0 = time.perf_counter()
            res = filt(fr.depth_mm, camera, fr.T_bd, fr.q, out=prev if reuse else None)
            dt = time.perf_counter() - t0
            prev = res
            fr = LogFrame(fr.index, fr.stamp_ns, fr.log_time_ns, fr.depth_mm, fr.q, fr.T_bd,
                          "", fr.gt, res, dt)
        if progress is not None:
            progress(fr)
        yield fr
