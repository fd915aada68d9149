"""LogWriter: typed, numpy-in helpers that record a log in the hri MCAP format.

While recording, the data goes to ``<path>.partial`` (see
:func:`partial_path`); :meth:`LogWriter.close` writes the summary and renames it
onto ``<path>`` when the recording completed; an interrupted or failed one is
finished but stays at ``<path>.partial``. A recording killed with SIGKILL leaves ``<path>.partial``
holding every chunk completed before the kill: ``hri doctor <path>.partial
--recover <out>`` rewrites it into a valid log.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any

import numpy as np

from hri_tools import __version__
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.logs import cdr_encode as cdr
from hri_tools.logs import cdr_tf
from hri_tools.logs import schemas as sch
from hri_tools.logs.errors import LogWriteError, RecordingInterrupted
from hri_tools.logs.mcap_write import ChunkedMcapWriter
from hri_tools.logs.robot_tf import RobotWrites
from hri_tools.logs.writer_checks import (
    check_camera_info,
    check_image,
    check_joint_arrays,
    check_string_map,
    check_transform,
    check_transforms,
    pointcloud_columns,
)
from hri_tools.logs.writer_series import SeriesWrites

PARTIAL_SUFFIX = ".partial"
_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def partial_path(path: str | Path) -> Path:
    """Where a recording to ``path`` lives until it is closed: ``<path>.partial``."""
    path = Path(path)
    return path.with_name(path.name + PARTIAL_SUFFIX)


class _Encoded(cdr.CdrBuffer):
    """A message already encoded (one contiguous buffer, encapsulation header included)."""

    def __init__(self, data: np.ndarray | bytearray) -> None:
        view = memoryview(data)
        self.parts = [view]
        self.pos = view.nbytes - 4


def _encoded_tf(stamps: Sequence[int], transforms: Sequence[tuple[str, str, np.ndarray]]
                ) -> _Encoded:
    return _Encoded(cdr_tf.tf_message(stamps, transforms))


class LogWriter(SeriesWrites, RobotWrites):
    """Record a log (context manager); see ``docs/log-format.md`` for topics and types.

    ``metadata`` becomes the ``hri`` metadata record (``format_version`` and
    ``hri_version`` are filled in), written at once so that it survives a crash.
    With ``handle_signals=True`` (main thread only) SIGINT and SIGTERM finish the
    file (kept at :attr:`partial`, never renamed onto ``path``), then raise
    :class:`RecordingInterrupted` in the recording loop (after the write in progress,
    if any). Timestamps are integer ns;
    ``log_time_ns`` (time of receipt) defaults to the header stamp. Bulk series and
    strings (:class:`~hri_tools.logs.writer_series.SeriesWrites`) and the robot
    (:class:`~hri_tools.logs.robot_tf.RobotWrites`) are written by its mixins.
    """

    def __init__(self, path: str | Path, metadata: Mapping[str, str] | None = None,
                 chunk_size: int = 4 * 1024 * 1024, *, compression: str = "zstd",
                 compression_level: int = 1, background: bool = False,
                 handle_signals: bool = False) -> None:
        self.path = Path(path)
        self.partial = partial_path(self.path)
        self._closed = False
        self._busy = False
        self._pending_signal: int | None = None
        self._old_handlers: dict[int, Any] = {}
        self._topics: dict[str, tuple[str, int]] = {}
        self._schema_ids: dict[str, int] = {}
        self._sequence: dict[int, int] = {}
        self._names_cache: dict[tuple[str, ...], bytes] = {}
        self._latched: set[str] = set()
        meta = {"format_version": sch.FORMAT_VERSION, "hri_version": __version__}
        meta.update(check_string_map(sch.METADATA_NAME, metadata or {}))
        if handle_signals and threading.current_thread() is not threading.main_thread():
            raise LogWriteError("handle_signals=True needs the main thread")
        self.partial.parent.mkdir(parents=True, exist_ok=True)
        try:  # never truncate an unfinished recording someone may still want to recover
            self._file = open(self.partial, "xb", buffering=0)  # noqa: SIM115 - see close()
        except FileExistsError:
            raise LogWriteError(f"{self.partial} exists (an unfinished recording?): recover it "
                                "with `hri doctor ... --recover` or delete it") from None
        try:
            self._mcap = ChunkedMcapWriter(
                self._file, profile=sch.PROFILE, library=f"hri {__version__}",
                chunk_size=chunk_size, compression=compression,
                compression_level=compression_level, background=background)
            self._mcap.add_metadata(sch.METADATA_NAME, meta)
        except BaseException:
            self._file.close()
            self.partial.unlink(missing_ok=True)  # ours (created exclusively), still empty
            raise
        if handle_signals:
            self._install_signal_handlers()

    # -- lifecycle -------------------------------------------------------------------

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        elif issubclass(exc_type, KeyboardInterrupt):
            self.close(status="interrupted")
        else:
            self.close(status="failed")

    def close(self, status: str = "complete") -> Path:
        """Finish the file and rename it onto ``path``; returns the file written.

        ``status`` (complete|interrupted|failed) goes in the ``hri_recording``
        metadata record. An ``interrupted`` or ``failed`` recording is finished (a
        valid MCAP) but left at :attr:`partial`, so a run that did not end never
        takes the final name (nor replaces an older file there).
        """
        if self._closed:
            return self.path if self.path.exists() else self.partial
        self._busy = True
        try:
            self._closed = True
            try:
                self._mcap.add_metadata(sch.STATUS_METADATA_NAME, {
                    "status": status, "messages": str(self._mcap.message_count)})
                self._mcap.finish()
            finally:
                self._file.close()
            if status != "complete":
                return self.partial
            os.replace(self.partial, self.path)
            return self.path
        finally:
            self._restore_signal_handlers()
            self._busy = False

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._closed

    # -- signals ---------------------------------------------------------------------

    def _install_signal_handlers(self) -> None:
        for sig in _SIGNALS:
            self._old_handlers[sig] = signal.signal(sig, self._on_signal)

    def _restore_signal_handlers(self) -> None:
        for sig, old in self._old_handlers.items():
            with contextlib.suppress(ValueError, TypeError):
                signal.signal(sig, old)
        self._old_handlers.clear()

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        if self._closed:
            return
        self._pending_signal = signum
        if not self._busy:  # writer state is consistent: finish now
            self._finish_interrupted()

    def _finish_interrupted(self) -> None:
        signum = self._pending_signal or signal.SIGINT
        self._pending_signal = None
        path = self.close(status="interrupted")
        raise RecordingInterrupted(int(signum), str(path))

    # -- plumbing --------------------------------------------------------------------

    @contextlib.contextmanager
    def _writing(self) -> Iterator[None]:
        """Around every write: refused once closed; a signal received meanwhile
        finishes the file after it (:meth:`_on_signal`), unless the write raised."""
        if self._closed:
            raise LogWriteError(f"{self.path}: writer is closed")
        self._busy = True
        try:
            yield
        finally:
            self._busy = False
        if self._pending_signal is not None:
            self._finish_interrupted()

    def _channel(self, topic: str, type_name: str) -> int:
        """The channel of ``topic`` (registered on first use; a topic ending with one of
        :data:`schemas.LATCHED_TOPICS`, ``/avoidance/tf_static`` too, or written by
        ``write_string(latched=True)`` with the latched QoS, :data:`schemas.LATCHED_QOS`)."""
        known = self._topics.get(topic)
        if known is not None:
            if known[0] != type_name:
                raise LogWriteError(f"topic {topic}: already written as {known[0]}, "
                                    f"not {type_name}")
            return known[1]
        if not topic.startswith("/"):
            raise LogWriteError(f"topic {topic!r}: must start with '/'")
        schema_id = self._schema_ids.get(type_name)
        if schema_id is None:
            schema_id = self._schema_ids[type_name] = self._mcap.register_schema(
                type_name, sch.SCHEMA_ENCODING, sch.SCHEMAS[type_name].encode())
        latched = topic in self._latched or topic.endswith(sch.LATCHED_TOPICS)
        channel_id = self._mcap.register_channel(topic, sch.MESSAGE_ENCODING, schema_id,
                                                 sch.LATCHED_QOS if latched else None)
        self._topics[topic] = (type_name, channel_id)
        self._sequence[channel_id] = 0
        return channel_id

    def _write(self, topic: str, type_name: str, stamp_ns: int, log_time_ns: int | None,
               build: Any, *args: Any) -> None:
        with self._writing():
            channel_id = self._channel(topic, type_name)
            buf: cdr.CdrBuffer = build(*args)
            log_time = int(stamp_ns if log_time_ns is None else log_time_ns)
            if log_time < 0:
                raise LogWriteError(f"topic {topic}: log time {log_time} ns is negative")
            self._sequence[channel_id] += 1
            self._mcap.add_message(channel_id, log_time, log_time, buf.parts, buf.size,
                                   self._sequence[channel_id])

    # -- typed helpers ---------------------------------------------------------------

    def write_depth(self, stamp_ns: int, depth_mm: np.ndarray,
                    frame_id: str = sch.DEPTH_FRAME, topic: str = sch.DEPTH_TOPIC,
                    log_time_ns: int | None = None) -> None:
        """A depth image: uint16 (H, W) millimetres, 0 = no reading (``16UC1``)."""
        check_image(f"{topic}: depth_mm", depth_mm, np.uint16, 2, 1)
        self._write(topic, sch.IMAGE, stamp_ns, log_time_ns, cdr.image, stamp_ns, frame_id,
                    depth_mm, "16UC1")

    def write_rgb(self, stamp_ns: int, rgb: np.ndarray, frame_id: str = sch.RGB_FRAME,
                  topic: str = sch.RGB_TOPIC, log_time_ns: int | None = None) -> None:
        """A colour image: uint8 (H, W, 3), ``rgb8``."""
        check_image(f"{topic}: rgb", rgb, np.uint8, 3, 3)
        self._write(topic, sch.IMAGE, stamp_ns, log_time_ns, cdr.image, stamp_ns, frame_id,
                    rgb, "rgb8")

    def write_labels(self, stamp_ns: int, labels: np.ndarray, frame_id: str = sch.DEPTH_FRAME,
                     topic: str = sch.GT_LABELS_TOPIC, log_time_ns: int | None = None) -> None:
        """A ground-truth label image: uint16 (H, W), ``16UC1`` (0 background,
        1..L robot link index + 1, 1000 + k obstacle k)."""
        check_image(f"{topic}: labels", labels, np.uint16, 2, 1)
        self._write(topic, sch.IMAGE, stamp_ns, log_time_ns, cdr.image, stamp_ns, frame_id,
                    labels, "16UC1")

    def write_image(self, topic: str, stamp_ns: int, frame_id: str, array: np.ndarray,
                    encoding: str, log_time_ns: int | None = None) -> None:
        """Any image of a known encoding (``schemas.IMAGE_ENCODINGS``), dtype and channels
        checked: e.g. ``bgr8`` uint8 (H, W, 3), ``mono8`` uint8 (H, W)."""
        spec = sch.IMAGE_ENCODINGS.get(encoding)
        if spec is None:
            raise LogWriteError(f"{topic}: unknown image encoding {encoding!r}")
        dtype, channels = np.dtype(spec[0]), spec[1]
        check_image(f"{topic}: {encoding}", np.asarray(array), dtype.type,
                     2 if channels == 1 else 3, channels)
        self._write(topic, sch.IMAGE, stamp_ns, log_time_ns, cdr.image, stamp_ns, frame_id,
                    array, encoding)

    def write_camera_info(self, stamp_ns: int, camera: PinholeCamera, frame_id: str,
                          topic: str, log_time_ns: int | None = None, *,
                          distortion: Any = None, distortion_model: str | None = None,
                          P: Any = None) -> None:
        """A ``CameraInfo``: K from ``camera``, R = I, P = [K | 0] unless given (3x4).
        ``distortion`` coefficients and ``distortion_model`` default to the camera's
        own (a :class:`~hri_tools.geometry.distortion.DistortedCamera`'s model and D),
        else ``plumb_bob`` with 5 zeros (a pinhole camera, the synthetic sensor)."""
        if not isinstance(camera, PinholeCamera):
            raise LogWriteError(f"{topic}: camera must be a PinholeCamera, "
                                f"got {type(camera).__name__}")
        K = camera.K
        P = np.hstack([K, np.zeros((3, 1))]) if P is None else np.asarray(P, dtype=float)
        own_d = getattr(camera, "d", None) if camera.distorted else None
        if distortion is None:
            distortion = own_d
        if distortion_model is None:
            distortion_model = getattr(camera, "model", "plumb_bob") if own_d is not None \
                else "plumb_bob"
        d = np.zeros(5) if distortion is None else np.asarray(distortion, dtype=float).ravel()
        if P.shape != (3, 4):
            raise LogWriteError(f"{topic}: P must be 3x4, got {P.shape}")
        check_camera_info(topic, width=int(camera.width), height=int(camera.height), K=K,
                          d=d, P=P)
        self._write(topic, sch.CAMERA_INFO, stamp_ns, log_time_ns, cdr.camera_info, stamp_ns,
                    frame_id, int(camera.width), int(camera.height), K, P, d,
                    str(distortion_model))

    def write_joint_state(self, stamp_ns: int, names: Sequence[str], position: Any,
                          velocity: Any = None, log_time_ns: int | None = None, *,
                          effort: Any = None, topic: str = sch.JOINT_STATES_TOPIC) -> None:
        """A ``JointState``: positions (rad or m), optional velocities and efforts."""
        key = tuple(names)
        n = len(key)
        arrays = []
        for field, values in (("position", position), ("velocity", velocity),
                              ("effort", effort)):
            a = np.zeros(0) if values is None else np.asarray(values, dtype=float).ravel()
            if values is not None and a.shape != (n,):
                raise LogWriteError(f"{topic}: {field} has {a.size} values for {n} names")
            arrays.append(a)
        if arrays[0].size != n:
            raise LogWriteError(f"{topic}: position is required ({n} values)")
        names_cdr = self._names_cache.get(key)
        if names_cdr is None:
            if not all(isinstance(x, str) for x in key):
                raise LogWriteError(f"{topic}: joint names must be str")
            names_cdr = self._names_cache[key] = cdr.names(key)
        check_joint_arrays(topic, key, arrays)
        self._write(topic, sch.JOINT_STATE, stamp_ns, log_time_ns, cdr.joint_state, stamp_ns,
                    names_cdr, *arrays)

    def write_tf(self, stamp_ns: int, transforms: Sequence[tuple[str, str, np.ndarray]],
                 static: bool = False, log_time_ns: int | None = None, *,
                 stamps_ns: Sequence[int] | None = None, topic: str | None = None) -> None:
        """A ``TFMessage`` on ``/tf`` (or ``/tf_static``): (parent, child, T), T the pose of
        child in parent; ``stamps_ns`` gives each transform its own stamp."""
        topic = topic or (sch.TF_STATIC_TOPIC if static else sch.TF_TOPIC)
        checked = check_transforms(topic, transforms)
        stamps = [int(stamp_ns)] * len(checked) if stamps_ns is None else \
            [int(t) for t in stamps_ns]
        if len(stamps) != len(checked):
            raise LogWriteError(f"{topic}: {len(stamps)} stamps for {len(checked)} transforms")
        self._write(topic, sch.TF_MESSAGE, stamp_ns, log_time_ns, _encoded_tf, stamps,
                    checked)

    def write_pose(self, topic: str, stamp_ns: int, frame_id: str, T: np.ndarray,
                   log_time_ns: int | None = None) -> None:
        """A ``PoseStamped``: pose T (4x4, or a (7,) ROS pose copied as it is) of a frame in
        ``frame_id``; refused as the readers refuse it (:func:`check_transform`)."""
        T = check_transform(f"{topic}: pose", T)
        self._write(topic, sch.POSE_STAMPED, stamp_ns, log_time_ns, cdr.pose_stamped, stamp_ns,
                    frame_id, T)

    def write_pose_array(self, topic: str, stamp_ns: int, frame_id: str,
                         poses: Sequence[np.ndarray], log_time_ns: int | None = None) -> None:
        """A ``PoseArray`` (e.g. obstacle poses in ``base_link``, in metadata order)."""
        checked = [check_transform(f"{topic}: pose {i}", T) for i, T in enumerate(poses)]
        self._write(topic, sch.POSE_ARRAY, stamp_ns, log_time_ns, cdr.pose_array, stamp_ns,
                    frame_id, checked)

    def write_target_observation(self, stamp_ns: int, u: float = float("nan"),
                                 v: float = float("nan"), area: float = 0.0,
                                 valid: bool = True, reason: str = "",
                                 position: Any = None, frame_id: str = sch.RGB_FRAME,
                                 topic: str = sch.TARGET_TOPIC,
                                 log_time_ns: int | None = None) -> None:
        """A ``hri_msgs/msg/TargetObservation``: centroid (u, v) px, area px², valid flag,
        reason (why not valid), optional target position (m) in ``frame_id``."""
        pos = None
        if position is not None:
            pos = np.asarray(position, dtype=float).ravel()
            if pos.shape != (3,):
                raise LogWriteError(f"{topic}: position must have 3 values, got {pos.size}")
        if valid and not (np.isfinite(u) and np.isfinite(v) and np.isfinite(area)):
            raise LogWriteError(f"{topic}: a valid observation needs finite u, v and area")
        self._write(topic, sch.TARGET_OBSERVATION, stamp_ns, log_time_ns, cdr.target_observation,
                    stamp_ns, frame_id, bool(valid), str(reason), float(u), float(v),
                    float(area), pos)

    def write_pointcloud(self, topic: str, stamp_ns: int, frame_id: str, points: np.ndarray,
                         log_time_ns: int | None = None,
                         fields: Mapping[str, np.ndarray] | None = None) -> None:
        """A ``PointCloud2`` (height 1): float32 x, y, z, then each extra field (N,) float32."""
        names, data = pointcloud_columns(topic, points, fields)
        is_dense = bool(np.all(np.isfinite(data)))
        self._write(topic, sch.POINT_CLOUD2, stamp_ns, log_time_ns, cdr.point_cloud2, stamp_ns,
                    frame_id, names, data, is_dense)

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """An extra MCAP metadata record (string map)."""
        with self._writing():
            self._mcap.add_metadata(str(name), check_string_map(name, data))
