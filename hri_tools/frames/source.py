"""A log opened for frames: its topics checked, the depth camera, the extrinsics, and
every depth frame with its joint state (model order) and camera pose T_bd.

A frame whose joint state (interpolated to its stamp), TF edge or ground-truth pose
is missing within the tolerance is yielded *skipped*, with the reason: it is not
filtered with a guess.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hri_tools.frames.extrinsics import Extrinsics, log_extrinsics
from hri_tools.frames.joints import check_joint_values, joint_order
from hri_tools.frames.topics import Topics, require_topic
from hri_tools.logs import DEFAULT_TOLERANCE_NS, LogReader, schemas
from hri_tools.logs.frames import iter_depth_frames

if TYPE_CHECKING:
    from hri_tools.geometry.camera import PinholeCamera
    from hri_tools.logs import CameraModel
    from hri_tools.robot import RobotModel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Frame:
    """One depth frame of a log, usable or skipped (``skipped`` gives the reason).

    ``depth``: (H, W) as read, uint16 mm (16UC1 at the default scale) or float32 m;
    ``q``: joint state at ``stamp_ns`` (model order; rad or m); ``T_bd``: the depth
    optical frame in the robot's root link; ``gt``: ground-truth labels, when asked for
    and logged at this stamp.
    """

    index: int
    stamp_ns: int
    log_time_ns: int
    depth: np.ndarray
    q: Array | None
    T_bd: Array | None
    skipped: str
    gt: NDArray[np.uint16] | None = None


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
               topics: Topics | None = None, tolerance_ns: int = DEFAULT_TOLERANCE_NS,
               start_ns: int | None = None, end_ns: int | None = None,
               with_labels: bool = False,
               for_frame: Callable[[str], Extrinsics] | None = None) -> Iterator[Frame]:
    """Every depth frame of ``topics.depth`` logged in [start_ns, end_ns) (ns) with its
    joint configuration and T_bd, or the reason it cannot be used; ground-truth labels
    when asked and present. A TF chain is for one image frame_id (``extrinsics.frame``):
    a frame with another one takes ``for_frame(frame_id)``'s, or is skipped."""
    tp = topics or Topics()
    order = joint_order(reader, model, tp.joints)
    labels = _Labels(reader, start_ns, end_ns) if with_labels else None
    for fr in iter_depth_frames(reader, tp.depth, joints_topic=tp.joints, start_ns=start_ns,
                                end_ns=end_ns, tolerance_ns=tolerance_ns,
                                require_camera_info=False, depth_scale=tp.depth_scale):
        gt = labels.at(fr.stamp_ns) if labels is not None else None
        if not fr.matched:
            reason = fr.joints.reason if fr.joints is not None else "no joint state"
            yield Frame(fr.index, fr.stamp_ns, fr.log_time_ns, fr.depth, None, None,
                        f"joint state: {reason}", gt)
            continue
        assert fr.joints is not None and fr.joints.position is not None
        q = np.asarray(fr.joints.position, dtype=float)[order]
        check_joint_values(reader, model, q, fr.stamp_ns, tp.joints)
        ext = extrinsics
        if ext.frame and fr.frame_id != ext.frame:
            if for_frame is None:
                yield Frame(fr.index, fr.stamp_ns, fr.log_time_ns, fr.depth, None, None,
                            f"frame_id {fr.frame_id!r}, not {ext.frame!r}", gt)
                continue
            ext = for_frame(fr.frame_id)
        pose = ext.at(fr.stamp_ns, q)
        if pose.T is None:
            yield Frame(fr.index, fr.stamp_ns, fr.log_time_ns, fr.depth, None, None,
                        pose.reason, gt)
            continue
        yield Frame(fr.index, fr.stamp_ns, fr.log_time_ns, fr.depth, q, pose.T, "", gt)


def first_frame_id(reader: LogReader, topic: str) -> str:
    """The header ``frame_id`` of the first image of ``topic`` ("" when it has none)."""
    for _, msg in reader.decoded(topic):
        return str(msg.frame_id)
    return ""



class FrameSource:
    """A log read for frames (module doc): topics checked on opening, the depth camera
    (:attr:`camera_model` from the depth camera_info, as the log's reader builds it)
    and the extrinsics (``extrinsics`` given: e.g. :func:`file_extrinsics`; None: from
    the log, :func:`log_extrinsics`, for the first depth image's header ``frame_id``).
    :attr:`notes`: what the caller should show, e.g. a CameraInfo in another frame."""

    def __init__(self, reader: LogReader, model: RobotModel, topics: Topics | None = None, *,
                 extrinsics: Extrinsics | None = None,
                 tolerance_ns: int = DEFAULT_TOLERANCE_NS, start_ns: int | None = None,
                 end_ns: int | None = None) -> None:
        self.reader = reader
        self.model = model
        self.topics = tp = topics or Topics()
        self.tolerance_ns = tolerance_ns
        require_topic(reader, tp.depth, schemas.IMAGE, "--depth-topic")
        require_topic(reader, tp.depth_camera_info, schemas.CAMERA_INFO, "--camera-info-topic")
        require_topic(reader, tp.joints, schemas.JOINT_STATE, "--joints-topic")
        self.camera_model: CameraModel = reader.camera_info(tp.depth_camera_info)
        self._span = (start_ns, end_ns)
        self._by_frame: dict[str, Extrinsics] = {}
        #: remarks on the log for the caller to show (never printed here)
        self.notes: list[str] = []
        # the images' own frame_id (the first header; each frame's is checked against it
        # in :func:`log_frames`), never the CameraInfo's
        frame_id = first_frame_id(reader, tp.depth)
        info_frame = self.camera_model.frame_id
        if info_frame and frame_id and info_frame != frame_id:
            self.notes.append(f"{tp.depth_camera_info}: CameraInfo frame_id {info_frame!r} "
                              f"differs from the images' {frame_id!r} ({tp.depth}); the "
                              "images' frame_id is used")
        if extrinsics is None:
            extrinsics = self._for_frame(frame_id)
        self.extrinsics = extrinsics

    def _for_frame(self, frame_id: str) -> Extrinsics:
        """The log's extrinsics for images in ``frame_id`` (each resolved once)."""
        ext = self._by_frame.get(frame_id)
        if ext is None:
            ext = log_extrinsics(self.reader, self.model, frame_id, self.topics.depth,
                                 tolerance_ns=self.tolerance_ns, start_ns=self._span[0],
                                 end_ns=self._span[1])
            self._by_frame[frame_id] = ext
        return ext

    @property
    def camera(self) -> PinholeCamera:
        """The depth camera (a pinhole, or a distorted one with its ray table)."""
        return self.camera_model.camera

    @property
    def count(self) -> int:
        """Depth images in the log."""
        return self.reader.topic(self.topics.depth).count

    def frames(self, *, start_ns: int | None = None, end_ns: int | None = None,
               with_labels: bool = False) -> Iterator[Frame]:
        """:func:`log_frames` over this source."""
        return log_frames(self.reader, self.model, self.extrinsics, topics=self.topics,
                          tolerance_ns=self.tolerance_ns, start_ns=start_ns, end_ns=end_ns,
                          with_labels=with_labels, for_frame=self._for_frame)
