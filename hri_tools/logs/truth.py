"""Ground-truth and calibration topics of a log, each decoded whole (they are small).

:class:`TruthTopics` is a mixin of :class:`~hri_tools.logs.reader.LogReader`: it
needs only the reader's ``topic``, ``topics`` and ``decoded``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hri_tools.logs import cdr_decode as dec
from hri_tools.logs import schemas as sch
from hri_tools.logs.errors import LogFormatError, LogTopicError

if TYPE_CHECKING:
    from hri_tools.logs.reader import ImageFrame
    from hri_tools.logs.topics import TopicInfo


@dataclass(frozen=True)
class PoseSeries:
    """Every PoseStamped of a topic: stamps (N,) ns, poses (N, 4, 4) in ``frame_id``."""

    topic: str
    frame_id: str
    stamps_ns: np.ndarray
    poses: np.ndarray


@dataclass(frozen=True)
class PointCloud:
    """One PointCloud2: xyz (N, 3) float32 and the other float32 fields (N,)."""

    stamp_ns: int
    frame_id: str
    points: np.ndarray
    fields: dict[str, np.ndarray]


class TruthTopics:
    """Accessors of the ground-truth, transform, target and point-cloud topics."""

    path: Path
    topics: dict[str, TopicInfo]

    def topic(self, name: str, type_name: str | None = None) -> TopicInfo:
        raise NotImplementedError

    def decoded(self, topic: str, start_ns: int | None = None, end_ns: int | None = None
                ) -> Iterator[tuple[int, Any]]:
        raise NotImplementedError

    def images(self, topic: str, start_ns: int | None = None, end_ns: int | None = None
               ) -> Iterator[ImageFrame]:
        raise NotImplementedError

    def poses(self, topic: str = sch.GT_CAMERA_POSE_TOPIC) -> PoseSeries:
        """Every PoseStamped of ``topic`` (e.g. the true T_bd on /ground_truth/camera_pose)."""
        self.topic(topic, sch.POSE_STAMPED)
        stamps, poses, frames = [], [], set()
        for _, (stamp, frame_id, T) in self.decoded(topic):
            stamps.append(stamp)
            poses.append(T)
            frames.add(frame_id)
        if len(frames) > 1:
            raise LogTopicError(f"{self.path}: topic {topic} mixes frames {sorted(frames)}")
        return PoseSeries(topic, frames.pop() if frames else "", np.array(stamps, dtype=np.int64),
                          np.array(poses).reshape(-1, 4, 4))

    def pose_arrays(self, topic: str = sch.GT_OBSTACLES_TOPIC
                    ) -> list[tuple[int, str, list[np.ndarray]]]:
        """Every PoseArray of ``topic``: (stamp_ns, frame_id, poses)."""
        self.topic(topic, sch.POSE_ARRAY)
        return [msg for _, msg in self.decoded(topic)]

    def labels(self, topic: str = sch.GT_LABELS_TOPIC, **kwargs: Any) -> Iterator[ImageFrame]:
        """Ground-truth label images (uint16, aligned with the depth image)."""
        return self.images(topic, **kwargs)

    def target_observations(self, topic: str = sch.TARGET_TOPIC
                            ) -> list[dec.TargetObservationMsg]:
        """Every calibration target observation of ``topic``."""
        self.topic(topic, sch.TARGET_OBSERVATION)
        return [msg for _, msg in self.decoded(topic)]

    def tf_static(self) -> dict[tuple[str, str], np.ndarray]:
        """Static transforms: (parent, child) -> pose of child in parent (latest wins)."""
        out: dict[tuple[str, str], np.ndarray] = {}
        if sch.TF_STATIC_TOPIC not in self.topics:
            return out
        self.topic(sch.TF_STATIC_TOPIC, sch.TF_MESSAGE)
        for _, transforms in self.decoded(sch.TF_STATIC_TOPIC):
            for tr in transforms:
                out[(tr.parent, tr.child)] = tr.T
        return out

    def tf(self, start_ns: int | None = None, end_ns: int | None = None
           ) -> Iterator[list[dec.TransformMsg]]:
        """TFMessages of ``/tf``."""
        self.topic(sch.TF_TOPIC, sch.TF_MESSAGE)
        for _, transforms in self.decoded(sch.TF_TOPIC, start_ns, end_ns):
            yield transforms

    def pointclouds(self, topic: str, start_ns: int | None = None, end_ns: int | None = None
                    ) -> Iterator[PointCloud]:
        """PointCloud2 messages with float32 fields, xyz as an (N, 3) view."""
        self.topic(topic, sch.POINT_CLOUD2)
        for _, msg in self.decoded(topic, start_ns, end_ns):
            yield pointcloud_arrays(msg, topic)


def pointcloud_arrays(msg: dec.PointCloud2Msg, topic: str) -> PointCloud:
    """Views of the float32 fields of a PointCloud2 (other datatypes are refused)."""
    n = msg.width * msg.height
    step = msg.point_step
    if msg.data.nbytes < n * step or msg.is_bigendian:
        raise LogFormatError(f"{topic}: point cloud data does not match its fields")
    cols: dict[str, np.ndarray] = {}
    for name, offset, datatype, count in msg.fields:
        if datatype != 7 or count != 1:
            raise LogTopicError(f"{topic}: field {name!r} is not a float32 scalar")
        cols[name] = (np.ndarray((n,), dtype="<f4", buffer=msg.data, offset=offset,
                                 strides=(step,)) if n else np.zeros(0, "<f4"))
    if not {"x", "y", "z"} <= cols.keys():
        raise LogTopicError(f"{topic}: point cloud without x, y, z fields")
    ox = next(f[1] for f in msg.fields if f[0] == "x")
    contiguous = [next(f[1] for f in msg.fields if f[0] == k) for k in "xyz"] == \
        [ox, ox + 4, ox + 8]
    if n == 0:
        points = np.zeros((0, 3), "<f4")
    elif contiguous:
        points = np.ndarray((n, 3), dtype="<f4", buffer=msg.data, offset=ox,
                            strides=(step, 4))
    else:
        points = np.stack([cols["x"], cols["y"], cols["z"]], axis=1)
    extra = {k: v for k, v in cols.items() if k not in ("x", "y", "z")}
    return PointCloud(msg.stamp_ns, msg.frame_id, points, extra)
