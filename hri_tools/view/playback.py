"""Play a log over a :class:`~hri_tools.view.server.ViewServer`: ``hri view``.

Every topic becomes a channel with the log's own schema and encodings (one per
topic; one per MCAP channel when a topic's channels disagree); the message bytes
are sent as the file holds them. Messages go out in log-time order, paced at
``speed`` × real time from the first subscription on, with the server's time
(the ``time`` capability) set to the log time, so that Foxglove's clock, TF
lookups and plots follow the log. Latched topics (:data:`~hri_tools.logs.schemas.LATCHED_TOPICS`:
``/tf_static``, ``/robot_description``, also under a prefix) are read first and sent
again at every start, seek and loop (after the playback state that says so: Foxglove
clears its scene and TF on a seek) and to every new subscriber, stamped with the
current log time, as a ROS transient-local publisher would. The Foxglove app's
playback controls (play, pause, seek, speed) act on the player; playback starts at the
first subscription unless the app has already asked for a state (a pause before
subscribing holds it paused); at the end it stops (``Ended``) or, with ``loop``,
starts over.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, NamedTuple

from foxglove.websocket import (
    PlaybackCommand,
    PlaybackControlRequest,
    PlaybackState,
    PlaybackStatus,
)

from hri_tools.logs import LogReader
from hri_tools.logs.schemas import LATCHED_TOPICS
from hri_tools.view.server import ViewServer

#: Longest sleep between two checks of pause, seek and stop (s).
TICK_S = 0.05
#: Time messages at most this often (s of wall time).
TIME_EVERY_S = 1 / 60
#: Wall time between a state that says it sought and the latched messages (s): the
#: SDK sends states and messages through two queues, in no fixed order between them.
SEEK_SETTLE_S = 0.05


class ServedTopic(NamedTuple):
    """One topic as served: name, type, encodings, messages in the log, latched."""

    topic: str
    type: str
    message_encoding: str
    schema_encoding: str
    count: int
    latched: bool


class _Message(NamedTuple):
    """One message to send: its MCAP channel, log time (ns) and bytes."""

    channel_id: int
    log_time_ns: int
    data: Any


@dataclass
class PlayStats:
    """What a player sent: messages, loops started over, seeks obeyed, the log time of
    the last message (ns; -1 before the first)."""

    messages: int = 0
    loops: int = 0
    seeks: int = 0
    last_ns: int = -1


def _is_latched(topic: str) -> bool:
    """``topic`` ends with a latched name (a foreign log's ``tf_static`` without its
    leading slash too)."""
    return f"/{topic.lstrip('/')}".endswith(LATCHED_TOPICS)


class _Clock:
    """Log time as a function of wall time: ``t = anchor + (now - wall) * speed``."""

    def __init__(self, t_ns: int, speed: float) -> None:
        self.speed = speed
        self.playing = False
        self._anchor = t_ns
        self._wall = time.monotonic()

    def now(self) -> int:
        """The current log time (ns)."""
        if not self.playing:
            return self._anchor
        return self._anchor + int((time.monotonic() - self._wall) * self.speed * 1e9)

    def set(self, t_ns: int, *, playing: bool | None = None, speed: float | None = None
            ) -> None:
        """Restart the clock at log time ``t_ns`` (and change state or speed)."""
        self._anchor = int(t_ns)
        self._wall = time.monotonic()
        if playing is not None:
            self.playing = playing
        if speed is not None:
            self.speed = speed


class LogPlayer:
    """Plays the log of ``reader`` on ``server`` (see the module docstring).

    ``speed``: log seconds per wall second (> 0); ``loop``: start over at the end.
    The server must have been started with this player's :meth:`control` as its
    control callback and the log's time range (:func:`serve_log` does both)."""

    def __init__(self, reader: LogReader, server: ViewServer, *, speed: float = 1.0,
                 loop: bool = False) -> None:
        if not speed > 0:
            raise ValueError(f"speed {speed!r}: must be > 0")
        self.reader = reader
        self.server = server
        self.loop = loop
        self.stats = PlayStats()
        self.start_ns, self.end_ns = reader.start_ns, reader.end_ns
        self._lock = threading.Lock()
        self._clock = _Clock(self.start_ns, speed)
        self._status = PlaybackStatus.Paused
        self._seek: int | None = None
        self._requested = False  # a control request came: no start at the subscription
        self._last_time = 0.0  # wall s of the last time op
        self._time_ns = -1  # the log time it sent
        self.topics: list[ServedTopic] = []
        self._channels: dict[int, Any] = {}
        self._latched: list[tuple[Any, bytes]] = []
        self._latched_topics: set[str] = set()
        self._streamed: list[str] = []
        self._advertise()

    def _advertise(self) -> None:
        r = self.reader
        layout = r.linear if r.linear is not None else r.index
        channels, schemas = layout.channels, layout.schemas
        for info in r.topics.values():
            groups = [info.channel_ids] if not info.conflict else \
                [(c,) for c in info.channel_ids]
            for ids in groups:
                ch = channels[ids[0]]
                sc = schemas.get(ch.schema_id)
                fx = self.server.channel(
                    info.topic, message_encoding=ch.message_encoding,
                    schema_name=sc.name if sc else "", schema_encoding=sc.encoding if sc else "",
                    schema=bytes(sc.data) if sc else b"")
                for c in ids:
                    self._channels[c] = fx
            latched = _is_latched(info.topic)
            self.topics.append(ServedTopic(info.topic, info.type, info.message_encoding,
                                           info.schema_encoding, info.count, latched))
            if latched:
                self._latched_topics.add(info.topic)
            else:
                self._streamed.append(info.topic)
        if self._latched_topics:
            for _, m in r.messages(sorted(self._latched_topics)):
                self._latched.append((self._channels[m.channel_id], bytes(m.data)))

    def state(self) -> tuple[PlaybackStatus, int, float]:
        """(status, current log time in ns, speed)."""
        with self._lock:
            return self._status, self._clock.now(), self._clock.speed

    # -- the Foxglove app's requests (called on the server's thread) -------------------

    def control(self, request: PlaybackControlRequest) -> PlaybackState:
        """Obey a playback-control request (seek, speed, play/pause); the new state."""
        with self._lock:
            self._requested = True
            did_seek = request.seek_time is not None
            if did_seek:
                t = min(max(int(request.seek_time), self.start_ns), self.end_ns)
                self._seek = t
                self._clock.set(t)
                if self._status == PlaybackStatus.Ended:
                    self._status = PlaybackStatus.Paused
            if request.playback_speed > 0:
                self._clock.set(self._clock.now(), speed=float(request.playback_speed))
            if request.playback_command == PlaybackCommand.Play:
                if self._status == PlaybackStatus.Ended:  # play at the end: from the start
                    self._seek = self.start_ns
                    self._clock.set(self.start_ns)
                    did_seek = True
                self._status = PlaybackStatus.Playing
                self._clock.set(self._clock.now(), playing=True)
            elif request.playback_command == PlaybackCommand.Pause:
                self._status = PlaybackStatus.Paused
                self._clock.set(self._clock.now(), playing=False)
            return PlaybackState(status=self._status, current_time=self._clock.now(),
                                 playback_speed=self._clock.speed, did_seek=did_seek,
                                 request_id=request.request_id)

    # -- the player (main thread) ------------------------------------------------------

    def run(self, stop: threading.Event, *, wait: bool = True) -> PlayStats:
        """Play until ``stop`` is set: from the first subscription (``wait``), or now;
        a client that asked for a state before (play, pause, seek) keeps it."""
        if wait and not self.server.wait_for_subscriber(stop):
            return self.stats
        with self._lock:
            if not self._requested:
                self._status = PlaybackStatus.Playing
                self._clock.set(self.start_ns, playing=True)
        position = self.start_ns
        did_seek = False
        while not stop.is_set():
            # the state first: on didSeek Foxglove clears its scene and TF, then the
            # latched topics come, stamped at the position played from
            self._state(did_seek)
            if did_seek:
                time.sleep(SEEK_SETTLE_S)
            self._send_latched(position)
            ended = self._play_from(position, stop)
            if stop.is_set():
                break
            if ended:
                if self.loop:
                    self.stats.loops += 1
                    with self._lock:
                        self._clock.set(self.start_ns)
                    position, did_seek = self.start_ns, True
                    continue
                with self._lock:
                    self._status = PlaybackStatus.Ended
                    self._clock.set(self.end_ns, playing=False)
                self._state(False)
                while not stop.is_set() and self._pending_seek() is None:
                    self._idle()
            seek = self._take_seek()
            if seek is not None:
                self.stats.seeks += 1
                position, did_seek = seek, True
        return self.stats

    def _pending_seek(self) -> int | None:
        with self._lock:
            return self._seek

    def _take_seek(self) -> int | None:
        with self._lock:
            seek, self._seek = self._seek, None
            return seek

    def _state(self, did_seek: bool) -> None:
        with self._lock:
            status, t, speed = self._status, self._clock.now(), self._clock.speed
        self.server.broadcast_state(status, t, speed, did_seek=did_seek)
        if did_seek:
            self._time_ns = -1
        self._tick(min(t, self.end_ns), force=True)

    def _tick(self, t_ns: int, *, force: bool = False) -> None:
        """Tell the clients the log time ``t_ns``: never backwards (but after a seek), at
        most every :data:`TIME_EVERY_S` of wall time unless ``force``."""
        wall = time.monotonic()
        if t_ns <= self._time_ns or (not force and wall - self._last_time < TIME_EVERY_S):
            return
        self._last_time, self._time_ns = wall, t_ns
        self.server.broadcast_time(t_ns)

    def _send_latched(self, t_ns: int) -> None:
        """The latched topics' messages, with log time ``t_ns`` (the current position)."""
        for channel, data in self._latched:
            channel.log(data, log_time=int(t_ns))

    def _idle(self) -> None:
        """Between messages: new subscribers of latched topics get them; time ticks."""
        with self._lock:
            playing, t = self._clock.playing, self._clock.now()
        if self.server.new_subscriptions() & self._latched_topics:
            self._send_latched(min(max(t, self.start_ns), self.end_ns))
        if playing:
            self._tick(min(t, self.end_ns))
        time.sleep(TICK_S)

    def _messages(self, start_ns: int) -> Iterator[_Message]:
        if not self._streamed:
            return
        for _, m in self.reader.messages(self._streamed, start_ns=start_ns):
            yield _Message(int(m.channel_id), int(m.log_time), m.data)

    def _play_from(self, start_ns: int, stop: threading.Event) -> bool:
        """Send the messages from ``start_ns`` on, paced by the clock; True at the end,
        False when stopped or asked to seek."""
        for cid, t, data in self._messages(start_ns):
            while True:
                if stop.is_set() or self._pending_seek() is not None:
                    return False
                with self._lock:
                    playing, now, speed = self._clock.playing, self._clock.now(), \
                        self._clock.speed
                if playing and now >= t:
                    break
                wait = (t - now) / speed / 1e9 if playing else TICK_S
                if wait > TICK_S or not playing:
                    self._idle()
                else:
                    time.sleep(wait)
            self._channels[cid].log(data if isinstance(data, bytes) else bytes(data),
                                    log_time=t)
            self.stats.messages += 1
            self.stats.last_ns = t
            wall = time.monotonic()
            if wall - self._last_time >= TIME_EVERY_S:
                self._tick(t)
                if self.server.new_subscriptions() & self._latched_topics:
                    self._send_latched(t)
        return True


def serve_log(reader: LogReader, *, name: str, host: str = "127.0.0.1", port: int = 8765,
              speed: float = 1.0, loop: bool = False) -> tuple[ViewServer, LogPlayer]:
    """Start a server for ``reader``'s log (its time range, playback control) and its
    player; the caller runs :meth:`LogPlayer.run` and stops the server."""
    holder: list[LogPlayer] = []

    def control(request: PlaybackControlRequest) -> PlaybackState | None:
        return holder[0].control(request) if holder else None

    end = max(reader.end_ns, reader.start_ns)
    server = ViewServer(name=name, host=host, port=port, time_range=(reader.start_ns, end),
                        control=control)
    try:
        player = LogPlayer(reader, server, speed=speed, loop=loop)
    except BaseException:
        server.stop()
        raise
    holder.append(player)
    return server, player
