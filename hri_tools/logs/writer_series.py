"""The writes of :class:`~hri_tools.logs.writer.LogWriter` that Foxglove-ready outputs add:
series of messages encoded in bulk (``TFMessage`` by :mod:`~hri_tools.logs.cdr_tf`,
``ControlStatus``, ``JointState`` and ``PoseStamped`` by
:mod:`~hri_tools.logs.cdr_series`) and ``std_msgs/msg/String`` topics, latched or not
(the URDF on ``/robot_description``, :class:`~hri_tools.logs.robot_tf.RobotWrites`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager

import numpy as np

from hri_tools.logs import cdr_encode as cdr
from hri_tools.logs import cdr_tf
from hri_tools.logs import schemas as sch
from hri_tools.logs.cdr_tf import EncodedSeries
from hri_tools.logs.errors import LogWriteError
from hri_tools.logs.mcap_write import ChunkedMcapWriter


class SeriesWrites:
    """A mixin of :class:`~hri_tools.logs.writer.LogWriter`, whose channel registry
    (``_channel``, ``_topics``, ``_latched``, ``_sequence``), ``_writing`` guard and
    ``_write`` do the writing."""

    _mcap: ChunkedMcapWriter
    _topics: dict[str, tuple[str, int]]
    _latched: set[str]
    _sequence: dict[int, int]
    _channel: Callable[[str, str], int]
    _writing: Callable[[], AbstractContextManager[None]]
    _write: Callable[..., None]

    def encode_tf_series(self, stamps_ns: Sequence[int] | np.ndarray,
                         frames: Sequence[tuple[str, str]], transforms: np.ndarray, *,
                         static: bool = False, log_times_ns: Sequence[int] | None = None,
                         topic: str | None = None) -> EncodedSeries:
        """M ``TFMessage`` s of the same (parent, child) ``frames``, encoded in one pass
        (same bytes as :meth:`write_tf`, without its per-transform cost); write them with
        :meth:`write_encoded`. ``transforms``: (M, n, 4, 4) pose of each child in its
        parent, or (M, n, 7) ROS poses (x, y, z, qx, qy, qz, qw) copied as they are;
        message m and its transforms are stamped ``stamps_ns[m]``."""
        topic = topic or (sch.TF_STATIC_TOPIC if static else sch.TF_TOPIC)
        return cdr_tf.encode_tf_series(stamps_ns, frames, transforms, topic=topic,
                                       log_times_ns=log_times_ns)

    def write_encoded(self, series: EncodedSeries, index: int | slice = slice(None)) -> None:
        """Write message ``index`` (or a slice, default all) of ``series`` (log times
        checked when it was encoded)."""
        picked = range(len(series.rows))[index]
        with self._writing():
            channel_id = self._channel(series.topic, series.type_name)
            rows, logs, size = series.rows, series.log_times_ns, int(series.rows.shape[1])
            seq = self._sequence[channel_id]
            add = self._mcap.add_message
            for k in ([picked] if isinstance(picked, int) else picked):
                seq += 1
                self._sequence[channel_id] = seq
                add(channel_id, logs[k], logs[k], [rows[k].data], size, seq)

    def write_encoded_many(self, series: Sequence[EncodedSeries], which: Sequence[int],
                           index: Sequence[int]) -> None:
        """Write message ``index[j]`` of ``series[which[j]]`` for each j in turn (several
        series merged in log-time order, :meth:`write_encoded` without its per-call cost);
        a channel is registered at its first message, as :meth:`write_encoded` does."""
        with self._writing():
            channels = [-1] * len(series)
            sizes = [int(s.rows.shape[1]) for s in series]
            seq = self._sequence
            add = self._mcap.add_message
            for i, k in zip(which, index, strict=True):
                c = channels[i]
                sr = series[i]
                if c < 0:
                    c = channels[i] = self._channel(sr.topic, sr.type_name)
                seq[c] += 1
                t = sr.log_times_ns[k]
                add(c, t, t, [sr.rows[k].data], sizes[i], seq[c])

    def write_string(self, topic: str, stamp_ns: int, text: str, *, latched: bool = False,
                     log_time_ns: int | None = None) -> None:
        """A ``std_msgs/msg/String`` (``stamp_ns``: its log time, the type has no header);
        ``latched``: the topic's channel carries the transient-local QoS
        (:data:`schemas.LATCHED_QOS`), as a latched ROS 2 publisher's does."""
        if not isinstance(text, str):
            raise LogWriteError(f"{topic}: data must be str, got {type(text).__name__}")
        if latched:
            if topic in self._topics and topic not in self._latched:
                raise LogWriteError(f"{topic}: already written as a topic that is not latched")
            self._latched.add(topic)
        self._write(topic, sch.STRING, stamp_ns, log_time_ns, cdr.string_message, text)
