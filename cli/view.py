"""``hri view``: serve a log to Foxglove over its WebSocket protocol; and the live
view of ``hri replay --view`` (:func:`live_view`)."""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from typing import Any

import click
from rich.table import Table

from cli.common import POSITIVE, console, emit_json, err_console

PORT = click.IntRange(0, 65535)
CONNECT_HINT = "Foxglove: Open connection → Foxglove WebSocket → {url}"


def _quiet_sdk() -> None:
    """The SDK logs each connection at INFO through Python's logging: warnings only."""
    import logging

    logging.getLogger("foxglove").setLevel(logging.WARNING)


@click.command("view")
@click.argument("source", metavar="LOG|DIR", type=click.Path())
@click.option("--port", type=PORT, default=8765, show_default=True,
              help="TCP port (0: any free port, printed).")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to listen on (0.0.0.0: every interface).")
@click.option("--speed", type=POSITIVE, default=1.0, show_default=True,
              help="Log seconds per wall second.")
@click.option("--loop", "loop_", is_flag=True, help="Start over at the end of the log.")
@click.option("--json", "as_json", is_flag=True,
              help="On stop, print what was served as JSON (the URL is on stderr).")
def view_cmd(source: str, port: int, host: str, speed: float, loop_: bool,
             as_json: bool) -> None:
    """Serve LOG (or the replay.mcap of an `hri replay` output DIR) to Foxglove over
    its WebSocket protocol, in log-time order at --speed; Ctrl-C stops."""
    from hri_tools.logs import LogReader
    from hri_tools.view.playback import serve_log
    from hri_tools.view.source import resolve_log

    _quiet_sdk()
    path = resolve_log(source)
    stop = threading.Event()
    out = err_console if as_json else console
    with LogReader(path) as reader:
        server, player = serve_log(reader, name=f"hri view {path.name}", host=host,
                                   port=port, speed=speed, loop=loop_)
        try:
            out.print(f"serving [bold]{path}[/bold] on [bold]{server.url}[/bold]",
                      highlight=False, soft_wrap=True)
            if not as_json:
                _topics_table(player.topics)
            out.print(f"{reader.duration_s:.1f} s of log at {speed:g}× real time"
                      f"{', looping' if loop_ else ''}; playback starts when a client "
                      f"subscribes. {CONNECT_HINT.format(url=server.url)}. Ctrl-C stops.",
                      highlight=False, soft_wrap=True)
            try:
                player.run(stop)
            except KeyboardInterrupt:
                stop.set()
        finally:
            server.stop()
    stats = player.stats
    out.print(f"stopped: sent {stats.messages} messages"
              f"{f', looped {stats.loops}×' if stats.loops else ''}"
              f"{f', {stats.seeks} seeks' if stats.seeks else ''}", highlight=False)
    if as_json:
        emit_json({"log": str(path), "url": server.url, "port": server.port,
                   "speed": speed, "loop": loop_,
                   "topics": [t._asdict() for t in player.topics],
                   "messages_sent": stats.messages, "loops": stats.loops,
                   "seeks": stats.seeks, "stopped": True})


def _topics_table(topics: list[Any]) -> None:
    t = Table(title="topics served (the log's own schemas and encodings)")
    for col in ("topic", "type", "encoding", "messages", ""):
        t.add_column(col, justify="right" if col == "messages" else "left", overflow="fold")
    for s in topics:
        t.add_row(s.topic, s.type or "schemaless", s.message_encoding, str(s.count),
                  "latched" if s.latched else "")
    console.print(t)


@contextlib.contextmanager
def live_view(config: Any, *, port: int, host: str = "127.0.0.1", run: str = "replay",
              single: bool = True) -> Iterator[Callable[[Any], None]]:
    """``hri replay --view``: a server on ``host``:``port`` publishing run ``run`` of
    the replay (``single``: the only one; its topics unprefixed) through the yielded
    ``on_frame`` callback (a :class:`~hri_tools.view.live.LiveReplay`, whose first
    frame waits for a client to subscribe)."""
    from hri_tools.robot import load_robot
    from hri_tools.view.live import LiveReplay
    from hri_tools.view.server import ViewServer

    _quiet_sdk()
    with ViewServer(name="hri replay --view", host=host, port=port) as server:
        live = LiveReplay(server, load_robot(config.robot), run=run, single=single)
        err_console.print(f"live view on [bold]{server.url}[/bold]: "
                          f"{CONNECT_HINT.format(url=server.url)}; the replay waits at its "
                          f"first frame for a client to subscribe (topics: "
                          f"{', '.join(live.topics)}). Ctrl-C stops.",
                          highlight=False, soft_wrap=True)
        yield live
        err_console.print(f"live view stopped after {live.frames} frames (waited "
                          f"{live.waited_s:.1f} s for the client, not counted in the replay's "
                          f"times); look again with `hri view OUT_DIR`", highlight=False,
                          soft_wrap=True)

