"""A Foxglove WebSocket server (``foxglove-sdk``) with its own channels and subscribers.

:class:`ViewServer` starts the SDK's server on its own :class:`foxglove.Context`
(so that two servers in one process never share channels), creates raw channels
that carry a log's own schemas and encodings (ros2msg + cdr: the bytes are sent
as they are, never re-encoded), and tracks subscriptions so that a player can
wait for the first client. Playback-control requests from the Foxglove app
(play, pause, seek, speed) go to the ``control`` callback, which answers with
the new :class:`PlaybackState`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import foxglove
from foxglove.websocket import (
    Capability,
    ChannelView,
    Client,
    PlaybackControlRequest,
    PlaybackState,
    PlaybackStatus,
    ServerListener,
)

from hri_tools.errors import InputError

#: How long a player waits after a client's latest subscription for its others (s): the
#: Foxglove app subscribes panel by panel within a few milliseconds (each new one
#: restarts the wait, up to :data:`SETTLE_MAX_S` after the first, for a loaded machine).
SETTLE_S = 0.3
SETTLE_MAX_S = 3.0

Control = Callable[[PlaybackControlRequest], PlaybackState | None]


class ViewError(InputError):
    """The live view cannot start (a port in use, a host that does not resolve)."""

    def __init__(self, message: str, *, host: str, port: int) -> None:
        super().__init__(message)
        self.host = host
        self.port = port


class _Listener(ServerListener):
    """The SDK's ServerListener: subscriptions and playback-control requests."""

    def __init__(self, server: ViewServer) -> None:
        self._server = server

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        self._server._subscribed(channel.topic)

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        return None

    def on_playback_control_request(self, request: PlaybackControlRequest
                                    ) -> PlaybackState | None:
        control = self._server.control
        return None if control is None else control(request)


class ViewServer:
    """A running Foxglove WebSocket server on ``host``:``port`` (context manager).

    ``time_range`` (first, last log time, ns) advertises a log's range and the
    playback-control capability (the app shows a seek bar and sends ``control``
    its requests); without it the server is live (the ``time`` capability only).
    Raises :class:`ViewError` when the port cannot be bound."""

    def __init__(self, *, name: str, host: str = "127.0.0.1", port: int = 8765,
                 time_range: tuple[int, int] | None = None,
                 control: Control | None = None) -> None:
        self.control = control
        self.context = foxglove.Context()
        self._lock = threading.Lock()
        self._first = threading.Event()
        self._topics: set[str] = set()
        self._new: set[str] = set()
        self._last_subscription = 0.0
        caps = [Capability.Time]
        if time_range is not None:
            caps.append(Capability.PlaybackControl)
        try:
            self._server = foxglove.start_server(
                name=name, host=host, port=port, capabilities=caps,
                server_listener=_Listener(self), context=self.context,
                playback_time_range=time_range)
        except RuntimeError as exc:
            reason = str(exc).removeprefix("FoxgloveError: ")
            raise ViewError(f"cannot serve on {host}:{port}: {reason}"
                            + (" (another server holds it: pick another --port)"
                               if "in use" in reason else ""), host=host, port=port) from None
        self.host = host
        self.port = int(self._server.port)

    @property
    def url(self) -> str:
        """The address Foxglove connects to on this machine (``ws://host:port``;
        ``localhost`` for a loopback or every-interface host)."""
        host = "localhost" if self.host in ("127.0.0.1", "::1", "0.0.0.0", "::") else self.host
        return f"ws://{host}:{self.port}"

    def __enter__(self) -> ViewServer:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stop()

    def stop(self) -> None:
        """Stop serving (clients are disconnected)."""
        self._server.stop()

    def channel(self, topic: str, *, message_encoding: str, schema_name: str = "",
                schema_encoding: str = "", schema: bytes = b"") -> foxglove.Channel:
        """A channel on ``topic`` whose messages are bytes in ``message_encoding``,
        described by the schema ``schema_name`` (``schema_encoding``, e.g. ros2msg)."""
        sc = foxglove.Schema(name=schema_name, encoding=schema_encoding, data=schema)
        return foxglove.Channel(topic, schema=sc, message_encoding=message_encoding,
                                context=self.context)

    def json_channel(self, topic: str, schema: dict[str, Any]) -> foxglove.Channel:
        """A JSON channel on ``topic`` described by the JSON Schema ``schema``."""
        return foxglove.Channel(topic, schema=schema, context=self.context)

    def _subscribed(self, topic: str) -> None:
        with self._lock:
            self._topics.add(topic)
            self._new.add(topic)
            self._last_subscription = time.monotonic()
        self._first.set()

    def new_subscriptions(self) -> set[str]:
        """The topics subscribed to since the last call (by any client)."""
        with self._lock:
            out, self._new = self._new, set()
        return out

    def wait_for_subscriber(self, stop: threading.Event | None = None,
                            timeout: float | None = None) -> bool:
        """Block until a client subscribes to a topic (then until :data:`SETTLE_S`
        passes without another subscription, at most :data:`SETTLE_MAX_S`), ``stop``
        is set, or ``timeout`` (s) passes; True when a client subscribed."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self._first.wait(0.05):
            if (stop is not None and stop.is_set()) or \
                    (deadline is not None and time.monotonic() > deadline):
                return False
        settled = time.monotonic() + SETTLE_MAX_S
        while True:
            with self._lock:
                quiet_until = self._last_subscription + SETTLE_S
            now = time.monotonic()
            if now >= quiet_until or now >= settled:
                return True
            time.sleep(min(quiet_until, settled) - now)

    def broadcast_time(self, t_ns: int) -> None:
        """Tell the clients the current (log) time, ns."""
        self._server.broadcast_time(int(t_ns))

    def broadcast_state(self, status: PlaybackStatus, t_ns: int, speed: float, *,
                        did_seek: bool = False) -> None:
        """Tell the clients the playback state (status, log time in ns, speed)."""
        self._server.broadcast_playback_state(PlaybackState(
            status=status, current_time=int(t_ns), playback_speed=float(speed),
            did_seek=did_seek, request_id=None))
