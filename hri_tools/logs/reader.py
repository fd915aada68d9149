"""LogReader: open a log, list its topics, iterate and decode its messages.

Depth frames with their interpolated joint states are in :mod:`frames`;
ground-truth and calibration accessors are methods here that decode a whole
(small) topic at once.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, BinaryIO

import numpy as np

from hri_tools.logs import cdr_decode as dec
from hri_tools.logs import mcap_read as mr
from hri_tools.logs import schemas as sch
from hri_tools.logs.cdr_decode import CdrError
from hri_tools.logs.errors import LogError, LogFormatError, LogTopicError
from hri_tools.logs.images import CameraModel, camera_model, image_array
from hri_tools.logs.interpolate import JointTrajectory

if TYPE_CHECKING:
    from hri_tools.logs.frames import DepthFrame

DECODERS: dict[str, Any] = {
    sch.IMAGE: dec.image,
    sch.CAMERA_INFO: dec.camera_info,
    sch.JOINT_STATE: dec.joint_state,
    sch.TF_MESSAGE: dec.tf_message,
    sch.POSE_STAMPED: dec.pose_stamped,
    sch.POSE_ARRAY: dec.pose_array,
    sch.POINT_CLOUD2: dec.point_cloud2,
    sch.TARGET_OBSERVATION: dec.target_observation,
}


def normalize_type(name: str) -> str:
    """``pkg/Type`` -> ``pkg/msg/Type`` (ROS 1 style names in foreign logs)."""
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


@dataclass(frozen=True)
class TopicInfo:
    """One topic (channel) of a log."""

    topic: str
    type: str
    channel_id: int
    count: int
    message_encoding: str
    schema_encoding: str


@dataclass(frozen=True)
class ImageFrame:
    """One image message: stamps, frame and a read-only numpy view of its pixels."""

    stamp_ns: int
    log_time_ns: int
    frame_id: str
    encoding: str
    array: np.ndarray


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


class LogReader:
    """A log opened for reading (context manager).

    ``validate_crcs``: None (default) checks each chunk's CRC32 unless its zstd
    frame carries a content checksum that decompression verifies anyway (hri
    logs do); True always checks the CRC32; False trusts the data.

    Every failure is a :class:`~hri_tools.logs.errors.LogError` naming the file
    and topic. Time ranges are MCAP log times: ``start_ns`` inclusive,
    ``end_ns`` exclusive.
    """

    def __init__(self, path: str | Path, validate_crcs: bool | None = None) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise LogError(f"{self.path}: no such log file")
        self._f: BinaryIO = open(self.path, "rb")  # noqa: SIM115 - closed in close()
        try:
            self.index = mr.read_index(self._f, self.path)
            self._metadata = mr.read_metadata(self._f, self.index)
        except BaseException:
            self._f.close()
            raise
        self._decoder = mr.ChunkDecoder(self.path, validate_crcs)
        counts = self.index.statistics.channel_message_counts if self.index.statistics else {}
        self.topics: dict[str, TopicInfo] = {}
        for ch in self.index.channels.values():
            schema = self.index.schemas.get(ch.schema_id)
            self.topics[ch.topic] = TopicInfo(
                ch.topic, normalize_type(schema.name) if schema else "", ch.id,
                int(counts.get(ch.id, 0)), ch.message_encoding,
                schema.encoding if schema else "")
        self._by_channel = {t.channel_id: t for t in self.topics.values()}

    @property
    def topics_by_id(self) -> dict[int, TopicInfo]:
        """Topics by MCAP channel id."""
        return self._by_channel

    def __enter__(self) -> LogReader:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        """Close the file."""
        self._f.close()

    # -- what is in the log ----------------------------------------------------------

    @property
    def profile(self) -> str:
        """MCAP profile (``ros2`` for our logs)."""
        return self.index.header.profile

    @property
    def library(self) -> str:
        """The library that wrote the file."""
        return self.index.header.library

    @property
    def message_count(self) -> int:
        """Messages in the log (from the summary statistics)."""
        st = self.index.statistics
        return int(st.message_count) if st else sum(t.count for t in self.topics.values())

    @property
    def start_ns(self) -> int:
        """Log time of the first message (ns)."""
        st = self.index.statistics
        if st and st.message_count:
            return int(st.message_start_time)
        return min((c.message_start_time for c in self.index.chunk_indexes), default=0)

    @property
    def end_ns(self) -> int:
        """Log time of the last message (ns)."""
        st = self.index.statistics
        if st and st.message_count:
            return int(st.message_end_time)
        return max((c.message_end_time for c in self.index.chunk_indexes), default=0)

    @property
    def duration_s(self) -> float:
        """End minus start log time (s)."""
        return (self.end_ns - self.start_ns) / 1e9

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """Metadata records by name (later records of the same name update earlier ones)."""
        out: dict[str, dict[str, str]] = {}
        for m in self._metadata:
            out.setdefault(m.name, {}).update(m.metadata)
        return out

    @property
    def hri_metadata(self) -> dict[str, str]:
        """The ``hri`` metadata record (empty for a foreign log)."""
        return self.metadata.get(sch.METADATA_NAME, {})

    def topic(self, name: str, type_name: str | None = None) -> TopicInfo:
        """The topic ``name`` (of type ``type_name`` if given), or :class:`LogTopicError`."""
        info = self.topics.get(name)
        if info is None:
            known = ", ".join(sorted(self.topics)) or "none"
            raise LogTopicError(f"{self.path}: no topic {name} (topics: {known})")
        if type_name is not None and info.type != type_name:
            raise LogTopicError(f"{self.path}: topic {name} is {info.type or 'schemaless'}, "
                                f"expected {type_name}")
        if type_name is not None and info.message_encoding != sch.MESSAGE_ENCODING:
            raise LogTopicError(f"{self.path}: topic {name} has message encoding "
                                f"{info.message_encoding!r}, expected cdr")
        return info

    # -- messages --------------------------------------------------------------------

    def read_chunk(self, ci: mr.ChunkIndex) -> bytes | memoryview:
        """The decoded records of one chunk of the index."""
        return mr.read_chunk(self._f, ci, self._decoder)

    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[tuple[TopicInfo, mr.RawMessage]]:
        """(topic, raw message) in log-time order; message data is a view (no copy)."""
        channels = None
        if topics is not None:
            channels = [self.topic(t).channel_id for t in topics]
        for m in mr.iter_messages(self._f, self.index, self._decoder, channels, start_ns,
                                  end_ns):
            info = self._by_channel.get(m.channel_id)
            if info is None:
                raise LogFormatError(f"{self.path}: message on unknown channel {m.channel_id}")
            yield info, m

    def decode(self, info: TopicInfo, m: mr.RawMessage, **kwargs: Any) -> Any:
        """Decode one message of ``info``'s type, errors naming the topic."""
        fn = DECODERS.get(info.type)
        if fn is None or info.message_encoding != sch.MESSAGE_ENCODING:
            raise LogTopicError(f"{self.path}: topic {info.topic}: cannot decode "
                                f"{info.type or 'schemaless'} ({info.message_encoding})")
        try:
            return fn(m.data, **kwargs)
        except CdrError as exc:
            raise LogFormatError(f"{self.path}: topic {info.topic}: message at log time "
                                 f"{m.log_time} ns does not decode as {info.type}: {exc}"
                                 ) from None

    def decoded(self, topic: str, start_ns: int | None = None, end_ns: int | None = None
                ) -> Iterator[tuple[int, Any]]:
        """(log time, decoded message) of one topic."""
        info = self.topic(topic)
        for _, m in self.messages([topic], start_ns, end_ns):
            yield m.log_time, self.decode(info, m)

    def images(self, topic: str, start_ns: int | None = None, end_ns: int | None = None
               ) -> Iterator[ImageFrame]:
        """Images of ``topic`` as read-only numpy views."""
        self.topic(topic, sch.IMAGE)
        for log_time, msg in self.decoded(topic, start_ns, end_ns):
            yield ImageFrame(msg.stamp_ns, log_time, msg.frame_id, msg.encoding,
                             image_array(msg, topic))

    def camera_info(self, topic: str) -> CameraModel:
        """The camera model of the first CameraInfo on ``topic``."""
        self.topic(topic, sch.CAMERA_INFO)
        for _, msg in self.decoded(topic):
            return camera_model(msg, topic)
        raise LogTopicError(f"{self.path}: topic {topic} has no messages")

    def image_camera(self, image_topic: str = sch.DEPTH_TOPIC) -> CameraModel:
        """The camera model of an image topic, from its ``camera_info`` sibling."""
        info_topic = sch.camera_info_topic(image_topic)
        if info_topic not in self.topics:
            raise LogTopicError(f"{self.path}: image topic {image_topic} has no camera_info "
                                f"({info_topic} missing)")
        return self.camera_info(info_topic)

    def joint_states(self, topic: str = sch.JOINT_STATES_TOPIC, start_ns: int | None = None,
                     end_ns: int | None = None) -> JointTrajectory:
        """Every joint state of ``topic`` (stamps must not go backwards), or those
        logged in [start_ns, end_ns) (log time)."""
        from hri_tools.logs.interpolate import JointStream

        info = self.topic(topic, sch.JOINT_STATE)
        if info.message_encoding == sch.MESSAGE_ENCODING:
            from hri_tools.logs.joint_block import block_trajectory

            traj = block_trajectory((bytes(m.data) for _, m in
                                     self.messages([topic], start_ns, end_ns)), topic)
            if traj is not None:
                return traj
        stream = JointStream(topic)
        cache: dict = {}
        for _, msg in self._decoded_js(topic, cache, start_ns, end_ns):
            stream.add(msg.stamp_ns, msg.names, msg.position, msg.velocity)
        n = len(stream.names or ())
        vel = None
        if stream.velocities is not None and stream.stamps:
            vel = np.array(stream.velocities).reshape(-1, n)
        return JointTrajectory(topic, stream.names or (), np.array(stream.stamps, dtype=np.int64),
                               np.array(stream.positions, dtype=float).reshape(-1, n), vel)

    def last_stamp(self, topic: str = sch.JOINT_STATES_TOPIC) -> int | None:
        """The header stamp of the last message (log time) of ``topic``, or None when
        it has none; reads only the chunks around the end of the topic."""
        from hri_tools.logs.chunk_scan import last_message

        last = last_message(self, topic)
        return None if last is None else int(self.decode(self.topic(topic), last).stamp_ns)

    def _decoded_js(self, topic: str, cache: dict, start_ns: int | None = None,
                    end_ns: int | None = None) -> Iterator[tuple[int, dec.JointStateMsg]]:
        info = self.topic(topic)
        for _, m in self.messages([topic], start_ns, end_ns):
            yield m.log_time, self.decode(info, m, names_cache=cache)

    def frames(self, topic: str = sch.DEPTH_TOPIC, **kwargs: Any) -> Iterator[DepthFrame]:
        """Depth frames with interpolated joint states: see :func:`frames.iter_depth_frames`."""
        from hri_tools.logs.frames import iter_depth_frames

        return iter_depth_frames(self, topic, **kwargs)

    # -- ground truth and calibration ------------------------------------------------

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
