"""Helpers of tests/view: a Foxglove WebSocket client (the ``websockets`` library,
protocol foxglove.sdk.v1) and ``hri`` servers started as subprocesses."""

from __future__ import annotations

import asyncio
import json
import os
import re
import signal
import struct
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from foxglove.websocket import PlaybackStatus

ROOT = Path(__file__).resolve().parents[2]
SUBPROTOCOL = "foxglove.sdk.v1"  # what the SDK's server accepts (foxglove.websocket.v1: 400)
URL = re.compile(r"ws://localhost:(\d+)")


@dataclass
class Session:
    """What a client saw: serverInfo, the advertised channels by topic, every message
    (log time ns, payload) by topic, the time ops (ns) and playback states."""

    info: dict[str, Any]
    channels: dict[str, dict[str, Any]]
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)
    times: list[int] = field(default_factory=list)
    states: list[bytes] = field(default_factory=list)


#: The playback state's opcode (server to client, foxglove.sdk.v1) and the SDK's
#: ``Ended`` status, as the server sends it.
STATE_OP = 5
ENDED = int(PlaybackStatus.Ended)


async def _session(port: int, topics: list[str], quiet_s: float, limit_s: float,
                   expect: dict[str, int] | None, after_end_s: float) -> Session:
    import websockets

    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                                  max_size=None) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        info = json.loads(await asyncio.wait_for(ws.recv(), 10))
        channels: dict[str, dict[str, Any]] = {}
        while not set(topics) <= set(channels):
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        subs = {i: t for i, t in enumerate(topics)}
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": channels[t]["id"]} for i, t in subs.items()]}))
        s = Session(info, channels, {t: [] for t in topics})
        deadline = time.monotonic() + limit_s
        ended = False
        while time.monotonic() < deadline:
            done = ended and (expect is None or all(
                len(s.messages[t]) >= n for t, n in expect.items()))
            try:
                m = await asyncio.wait_for(ws.recv(), after_end_s if done else quiet_s)
            except (TimeoutError, asyncio.TimeoutError):
                break
            except websockets.ConnectionClosed:
                break
            if isinstance(m, str):
                op = json.loads(m)
                if op["op"] == "advertise":
                    s.channels.update({c["topic"]: c for c in op["channels"]})
                continue
            if m[0] == 1:  # message data: u32 subscription, u64 log time, payload
                sub, t = struct.unpack_from("<IQ", m, 1)
                s.messages[subs[sub]].append((t, bytes(m[13:])))
            elif m[0] == 2:  # time
                s.times.append(struct.unpack_from("<Q", m, 1)[0])
            else:
                s.states.append(bytes(m))
                ended = ended or (m[0] == STATE_OP and m[1] == ENDED)
        return s


def listen(port: int, topics: list[str], *, quiet_s: float = 2.0, limit_s: float = 60.0,
           expect: dict[str, int] | None = None, after_end_s: float = 0.3) -> Session:
    """Connect, subscribe to ``topics`` and collect until ``quiet_s`` without a message
    (or the server closes). Once the playback state says ``Ended`` and each topic of
    ``expect`` has at least its count (the messages and the states come through two
    queues of the server, in no fixed order between them), ``after_end_s`` of quiet
    ends it: anything the server still sends within that comes too."""
    return asyncio.run(_session(port, topics, quiet_s, limit_s, expect, after_end_s))


class Server:
    """``hri ARGS`` in a subprocess; :meth:`port` reads the URL it prints."""

    def __init__(self, *args: str, stream: str = "stdout") -> None:
        env = {**os.environ, "COLUMNS": "200"}
        self.proc = subprocess.Popen([sys.executable, "-m", "hri_tools", *args], cwd=ROOT,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, env=env)
        self._stream = self.proc.stdout if stream == "stdout" else self.proc.stderr
        self.lines: list[str] = []

    def port(self, timeout: float = 120.0) -> int:
        deadline = time.monotonic() + timeout
        assert self._stream is not None
        while time.monotonic() < deadline:
            line = self._stream.readline()
            if not line:
                raise AssertionError(f"server ended: {self.finish()}")
            self.lines.append(line)
            m = URL.search(line)
            if m:
                return int(m.group(1))
        raise AssertionError("no ws:// URL printed")

    def interrupt(self) -> tuple[int, str, str]:
        self.proc.send_signal(signal.SIGINT)
        return self.finish()

    def finish(self, timeout: float = 120.0) -> tuple[int, str, str]:
        out, err = self.proc.communicate(timeout=timeout)
        head = "".join(self.lines)
        return self.proc.returncode, (head + out) if self._stream is self.proc.stdout \
            else out, (head + err) if self._stream is self.proc.stderr else err


def decode(schema_name: str, schema_text: str, data: bytes) -> Any:
    """A CDR message decoded by mcap_ros2 (the maintained decoder) from its schema."""
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    sc = Schema(id=1, name=schema_name, encoding="ros2msg", data=schema_text.encode())
    decoder = DecoderFactory().decoder_for("cdr", sc)
    assert decoder is not None
    return decoder(data)
