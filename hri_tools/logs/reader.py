"""LogReader: open a log, list its topics, iterate and decode its messages.

Messages are read through the ``mcap`` library: its indexed reader when the
summary is complete and consistent, a linear scan of the data section otherwise
(:mod:`layout`, :mod:`linear`). All channels of a topic form one stream in
log-time order. Depth frames with their interpolated joint states are in
:mod:`frames`, joint-state blocks in :mod:`joint_block`; on indexed logs these two
take the compiled chunk scan (:mod:`chunk_scan`), which a benchmark in the same run
shows faster than the library (docs/benchmarks.md). Ground-truth and calibration
accessors are methods here that decode a whole (small) topic at once. Every value
decoded is checked by :mod:`validate`.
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
from hri_tools.logs import validate as val
from hri_tools.logs.cdr_decode import CdrError
from hri_tools.logs.errors import LogError, LogFormatError, LogTopicError, LogValueError
from hri_tools.logs.images import CameraModel, camera_model, image_array
from hri_tools.logs.interpolate import JointTrajectory
from hri_tools.logs.layout import (
    LIBRARY_ERRORS,
    RECOVER_HINT,
    BoundedFile,
    Layout,
    read_layout,
)
from hri_tools.logs.topics import (
    CHECKS,
    DECODERS,
    TopicInfo,
    decode_checked,
    normalize_type,
    topic_table,
)
from hri_tools.logs.truth import PointCloud, PoseSeries, TruthTopics, pointcloud_arrays

__all__ = ["CHECKS", "DECODERS", "ImageFrame", "LogReader", "PointCloud", "PoseSeries",
           "TopicInfo", "decode_checked", "normalize_type", "pointcloud_arrays", "topic_table"]

if TYPE_CHECKING:
    from hri_tools.logs.frames import DepthFrame
    from hri_tools.logs.linear import LinearIndex


def library_error(exc: BaseException) -> str:
    """One line for an error the mcap library (or a decompressor) raised."""
    name = type(exc).__name__
    if name == "CRCValidationError":
        return f"chunk CRC mismatch (corrupt data): {exc}"
    if name == "ZstdError":
        return f"chunk cannot decompress (corrupt data): {exc}"
    return f"{name}: {exc}"


def _zstd_errors() -> tuple[type[BaseException], ...]:
    import zstandard

    return (zstandard.ZstdError,)


@dataclass(frozen=True)
class ImageFrame:
    """One image message: stamps, frame and a read-only numpy view of its pixels."""

    stamp_ns: int
    log_time_ns: int
    frame_id: str
    encoding: str
    array: np.ndarray


class LogReader(TruthTopics):
    """A log opened for reading (context manager).

    ``validate_crcs``: None (default) checks each chunk's CRC32, except on the
    compiled path for a zstd frame carrying a content checksum that decompression
    verifies anyway (hri logs do); True always checks the CRC32; False trusts the
    data (the library path then checks nothing either).

    ``index`` is the file's :class:`~hri_tools.logs.layout.Layout`; ``index.indexed``
    says whether the summary is used (else the data section was scanned once).
    ``compiled=False`` reads everything through the ``mcap`` library (the peer of
    the compiled chunk scan in benchmarks/bench_logs.py).
    Every failure is a :class:`~hri_tools.logs.errors.LogError` naming the file
    and topic. Time ranges are MCAP log times: ``start_ns`` inclusive, ``end_ns``
    exclusive.
    """

    def __init__(self, path: str | Path, *, validate_crcs: bool | None = None,
                 compiled: bool = True) -> None:
        self.path = Path(path)
        self._allow_compiled = compiled
        if not self.path.is_file():
            raise LogError(f"{self.path}: no such log file")
        self.validate_crcs = validate_crcs
        self._f: BinaryIO = open(self.path, "rb")  # noqa: SIM115 - closed in close()
        self.linear: LinearIndex | None = None
        try:
            self.index: Layout = read_layout(self._f, self.path)
            if self.index.indexed:
                self._metadata = self._indexed_metadata()
                st = self.index.statistics
                assert st is not None
                counts = dict(st.channel_message_counts)
                channels, schemas = self.index.channels, self.index.schemas
            else:
                from hri_tools.logs.linear import scan_linear

                self.linear = scan_linear(self.path, self.index.size, validate_crcs is not False)
                self._metadata = self.linear.metadata
                ids, n = np.unique(self.linear.channel, return_counts=True)
                counts = {int(c): int(k) for c, k in zip(ids, n, strict=True)}
                channels, schemas = self.linear.channels, self.linear.schemas
        except BaseException:
            self._f.close()
            raise
        self._bounded = BoundedFile(self._f, self.index.size)
        self._library = None
        self._decoder = mr.ChunkDecoder(self.path, validate_crcs)
        self._lz4_checked = False
        self.topics: dict[str, TopicInfo] = topic_table(channels, schemas, counts)
        self._by_channel = {c: t for t in self.topics.values() for c in t.channel_ids}

    def _indexed_metadata(self) -> list:
        """Metadata records found by the walk of the data section (:mod:`layout`)."""
        from mcap.records import Metadata

        from hri_tools.logs.layout import read_record

        return [read_record(self._f, off, self.index.footer.summary_start, self.path, Metadata)
                for off in self.index.metadata_offsets]

    @property
    def topics_by_id(self) -> dict[int, TopicInfo]:
        """Topics by MCAP channel id (every channel of a topic maps to it)."""
        return self._by_channel

    @property
    def compiled(self) -> bool:
        """True when the compiled chunk scan reads this log's depth frames and joint
        states (an indexed layout, and not opened with ``compiled=False``)."""
        return self.index.indexed and self._allow_compiled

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
        """Messages in the log."""
        if self.linear is not None:
            return len(self.linear.channel)
        st = self.index.statistics
        assert st is not None
        return int(st.message_count)

    @property
    def start_ns(self) -> int:
        """Log time of the first message (ns; 0 for an empty log)."""
        if self.linear is not None:
            return int(self.linear.log_time.min()) if len(self.linear.log_time) else 0
        st = self.index.statistics
        assert st is not None
        return int(st.message_start_time) if st.message_count else 0

    @property
    def end_ns(self) -> int:
        """Log time of the last message (ns; 0 for an empty log)."""
        if self.linear is not None:
            return int(self.linear.log_time.max()) if len(self.linear.log_time) else 0
        st = self.index.statistics
        assert st is not None
        return int(st.message_end_time) if st.message_count else 0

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
        if info.conflict:
            raise LogTopicError(f"{self.path}: topic {name}: {info.conflict}")
        if type_name is not None and info.type != type_name:
            raise LogTopicError(f"{self.path}: topic {name} is {info.type or 'schemaless'}, "
                                f"expected {type_name}")
        if type_name is not None and info.message_encoding != sch.MESSAGE_ENCODING:
            raise LogTopicError(f"{self.path}: topic {name} has message encoding "
                                f"{info.message_encoding!r}, expected cdr (convert the bag "
                                "with `hri convert`)")
        if type_name is not None and self.profile == "ros1":
            raise LogTopicError(f"{self.path}: MCAP profile 'ros1' (ROS 1 messages), expected "
                                "ros2 cdr (convert the bag with `hri convert`)")
        return info

    # -- messages --------------------------------------------------------------------

    def read_chunk(self, ci: mr.ChunkIndex) -> bytes | memoryview:
        """The decoded records of one chunk of the index (compiled path)."""
        return mr.read_chunk(self._f, ci, self._decoder)

    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[tuple[TopicInfo, Any]]:
        """(topic, message) in log-time order, every channel of a topic merged; a message
        has ``channel_id``, ``log_time``, ``publish_time``, ``sequence`` and ``data``."""
        from mcap.exceptions import McapError

        names = None if topics is None else [self.topic(t).topic for t in topics]
        try:
            if self.linear is not None:
                from hri_tools.logs.linear import iter_linear

                chans = None if names is None else \
                    {c for t in names for c in self.topics[t].channel_ids}
                it: Iterator[Any] = iter_linear(self.path, self.index.size, self.linear, chans,
                                                start_ns, end_ns, self.validate_crcs is not False)
            else:
                self._check_lz4_chunks()
                it = (m for _, _, m in self._reader().iter_messages(
                    topics=names, starting_at=start_ns, ending_before=end_ns,
                    log_time_order=True))
            for m in it:
                info = self._by_channel.get(m.channel_id)
                if info is None:
                    raise LogFormatError(f"{self.path}: message on unknown channel "
                                         f"{m.channel_id}")
                yield info, m
        except LogError:
            raise
        except (McapError, *LIBRARY_ERRORS, *_zstd_errors()) as exc:
            raise LogFormatError(f"{self.path}: cannot read messages: {library_error(exc)}; "
                                 f"{RECOVER_HINT}") from None

    def _check_lz4_chunks(self) -> None:
        """Decompress each lz4 chunk once, bounded by its declared size, before the
        library reads it: the library decompresses lz4 without a limit, and an lz4
        frame can expand far past what its chunk declares (a decompression bomb)."""
        if self._lz4_checked:
            return
        for ci in self.index.chunk_indexes:
            if ci.compression == "lz4":
                mr.read_chunk(self._f, ci, self._decoder)
        self._lz4_checked = True

    def _reader(self) -> Any:
        """The library's indexed reader over this file (sizes bounded)."""
        if self._library is None:
            from mcap.reader import SeekingReader

            self._f.seek(0)
            self._library = SeekingReader(self._bounded,
                                          validate_crcs=self.validate_crcs is not False,
                                          record_size_limit=self.index.record_limit)
        return self._library

    def decode(self, info: TopicInfo, m: Any, **kwargs: Any) -> Any:
        """Decode one message of ``info``'s type and check its values (:mod:`validate`),
        errors naming the topic."""
        if info.type not in DECODERS or info.message_encoding != sch.MESSAGE_ENCODING:
            raise LogTopicError(f"{self.path}: topic {info.topic}: cannot decode "
                                f"{info.type or 'schemaless'} ({info.message_encoding})")
        try:
            return decode_checked(info.type, info.topic, m.data, **kwargs)
        except val.BadValueError as exc:
            raise LogValueError(self.path, info.topic, exc.field, exc.detail,
                                m.log_time) from None
        except (CdrError, ValueError) as exc:  # a decoder's own ValueError: same one line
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
        from hri_tools.logs.joint_block import read_trajectory

        self.topic(topic, sch.JOINT_STATE)
        traj = read_trajectory(self, topic, start_ns, end_ns)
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
