"""The player behind ``hri view``: pause, seek, play and speed as the Foxglove app asks
them (its playback-control requests), the end, and --loop."""

from __future__ import annotations

import asyncio
import json
import struct
import threading
import time
from types import SimpleNamespace

import pytest
from fox_client import ROOT
from foxglove.websocket import PlaybackCommand, PlaybackStatus

from hri_tools.logs import LogReader
from hri_tools.view.playback import serve_log

LOG = ROOT / "fixtures" / "operator_approach.mcap"  # 4 s, 2051 messages


def _request(command=None, *, speed: float = 1.0, seek: int | None = None):
    """A playback-control request as the SDK hands it to the listener."""
    return SimpleNamespace(playback_command=command, playback_speed=speed, seek_time=seek,
                           request_id="r1")


def _until(predicate, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


@pytest.fixture()
def player():
    reader = LogReader(LOG)
    server, player = serve_log(reader, name="test", port=0, speed=2.0)
    stop = threading.Event()
    thread = threading.Thread(target=player.run, args=(stop,), kwargs={"wait": False})
    thread.start()
    yield player
    stop.set()
    thread.join(10)
    server.stop()
    reader.close()
    assert not thread.is_alive()


def test_pause_holds_then_seek_and_play_resume_from_the_seek(player):
    _until(lambda: player.stats.messages > 10)
    state = player.control(_request(PlaybackCommand.Pause, speed=2.0))
    assert state.status == PlaybackStatus.Paused and state.request_id == "r1"
    time.sleep(0.1)  # a message already waited for may still go out
    sent = player.stats.messages
    time.sleep(0.4)
    assert player.stats.messages == sent  # paused: nothing more
    state = player.control(_request(PlaybackCommand.Play, speed=2.0, seek=3_000_000_000))
    assert state.did_seek and state.status == PlaybackStatus.Playing
    assert state.current_time == pytest.approx(3e9, abs=5e7)
    _until(lambda: player.stats.last_ns >= 3_000_000_000)
    assert player.stats.seeks == 1
    _until(lambda: player.state()[0] == PlaybackStatus.Ended)
    assert player.stats.last_ns == LogReader(LOG).end_ns
    # play at the end starts over
    state = player.control(_request(PlaybackCommand.Play, speed=50.0))
    assert state.did_seek and state.playback_speed == 50.0
    _until(lambda: player.stats.seeks == 2)


def test_loop_starts_over_at_the_end():
    with LogReader(LOG) as reader:
        server, player = serve_log(reader, name="test", port=0, speed=40.0, loop=True)
        stop = threading.Event()
        thread = threading.Thread(target=player.run, args=(stop,), kwargs={"wait": False})
        thread.start()
        try:
            _until(lambda: player.stats.loops >= 2, timeout=60)
        finally:
            stop.set()
            thread.join(10)
            server.stop()
    # each pass sends every message but the latched /tf_static (sent at each start)
    assert player.stats.messages >= 2 * (reader.message_count - 1)


def test_speed_must_be_positive():
    with LogReader(LOG) as reader, pytest.raises(ValueError, match="speed"):
        serve_log(reader, name="test", port=0, speed=0.0)


def _control(command: int, speed: float, seek_ns: int | None, request_id: bytes) -> bytes:
    """A client's binary playback-control request (opcode 3): command (0 play, 1 pause),
    speed f32, had_seek, seek time u64 ns, request id (u32 length + bytes)."""
    return bytes([3]) + struct.pack("<BfBQI", command, speed, seek_ns is not None,
                                    seek_ns or 0, len(request_id)) + request_id


def _state(frame: bytes) -> tuple[int, int, float, bool, bytes]:
    """A server's playback state (opcode 5): status, time ns, speed, did_seek, request id."""
    status, t, speed, did_seek, n = struct.unpack_from("<BQfBI", frame, 1)
    return status, t, speed, bool(did_seek), frame[19:19 + n]


async def _pause_then_seek(port: int) -> dict[str, list]:
    import websockets

    seen: dict[str, list] = {"tf": [], "states": []}
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"],
                                  max_size=None) as ws:
        await ws.recv()
        chans = {c["topic"]: c["id"] for c in json.loads(await ws.recv())["channels"]}
        await ws.send(json.dumps({"op": "subscribe",
                                  "subscriptions": [{"id": 1, "channelId": chans["/tf"]}]}))

        async def read(seconds: float) -> None:
            deadline = time.monotonic() + seconds
            while (left := deadline - time.monotonic()) > 0:
                try:
                    m = await asyncio.wait_for(ws.recv(), left)
                except (TimeoutError, asyncio.TimeoutError):
                    return
                if isinstance(m, bytes) and m[0] == 1:
                    seen["tf"].append(struct.unpack_from("<Q", m, 5)[0])
                elif isinstance(m, bytes) and m[0] == 5:
                    seen["states"].append(_state(m))

        await read(0.6)  # the first subscription settles in 0.3 s, then 200 /tf a second
        seen["before_pause"] = [len(seen["tf"])]
        await ws.send(_control(1, 2.0, None, b"pause-1"))
        await read(0.3)
        seen["paused_at"] = [len(seen["tf"])]
        await read(0.5)
        seen["after_wait"] = [len(seen["tf"])]
        await ws.send(_control(0, 2.0, 3_000_000_000, b"seek-1"))
        await read(0.6)
    return seen


def test_the_apps_playback_controls_over_the_wire():
    """Pause and seek as the Foxglove app sends them (binary opcode 3), answered with
    playback states (opcode 5) carrying the request id."""
    with LogReader(LOG) as reader:
        server, player = serve_log(reader, name="test", port=0, speed=2.0)
        stop = threading.Event()
        thread = threading.Thread(target=player.run, args=(stop,))
        thread.start()
        try:
            seen = asyncio.run(_pause_then_seek(server.port))
        finally:
            stop.set()
            thread.join(10)
            server.stop()
    assert seen["before_pause"][0] > 10
    assert seen["after_wait"] == seen["paused_at"]  # paused: no /tf for 0.5 s
    replies = {s[4]: s for s in seen["states"] if s[4]}
    assert replies[b"pause-1"][0] == 1  # Paused
    status, t, _, did_seek, _ = replies[b"seek-1"]
    assert status == 0 and did_seek and t == pytest.approx(3e9, abs=5e7)  # Playing from 3 s
    after = seen["tf"][seen["after_wait"][0]:]
    assert after and min(after) >= 3_000_000_000 and after == sorted(after)


async def _connect_and_run(port: int, script) -> list[tuple]:
    """Connect, read serverInfo and the channels, run ``script(ws, subscribe, read,
    events)``; the events in arrival order: ("msg", topic, log time ns), ("state", status, time ns,
    did_seek, request id)."""
    import websockets

    events: list[tuple] = []
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"],
                                  max_size=None) as ws:
        await ws.recv()
        chans = {c["topic"]: c["id"] for c in json.loads(await ws.recv())["channels"]}
        topics: dict[int, str] = {}

        async def subscribe(*names: str) -> None:
            subs = [{"id": len(topics) + i, "channelId": chans[t]} for i, t in enumerate(names)]
            topics.update({s["id"]: t for s, t in zip(subs, names, strict=True)})
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

        async def read(seconds: float) -> None:
            deadline = time.monotonic() + seconds
            while (left := deadline - time.monotonic()) > 0:
                try:
                    m = await asyncio.wait_for(ws.recv(), left)
                except (TimeoutError, asyncio.TimeoutError):
                    return
                if isinstance(m, bytes) and m[0] == 1:
                    sub, t = struct.unpack_from("<IQ", m, 1)
                    events.append(("msg", topics[sub], t))
                elif isinstance(m, bytes) and m[0] == 5:
                    events.append(("state", *_state(m)))

        await script(ws, subscribe, read, events)
    return events


def _serve(script) -> list[tuple]:
    with LogReader(LOG) as reader:
        server, player = serve_log(reader, name="test", port=0, speed=2.0)
        stop = threading.Event()
        thread = threading.Thread(target=player.run, args=(stop,))
        thread.start()
        try:
            return asyncio.run(_connect_and_run(server.port, script))
        finally:
            stop.set()
            thread.join(10)
            server.stop()


def test_latched_topics_come_after_the_seek_state_at_the_seek_time():
    """Foxglove clears its scene and TF on a state with didSeek: after each seek a
    /tf_static must follow the last such state (else the camera frame vanishes),
    stamped at the position sought. Five seeks: the SDK sends states and messages in
    no fixed order between its two queues, so a wrong order shows at least once."""
    targets = [3_000_000_000, 1_000_000_000, 2_000_000_000, 500_000_000, 2_500_000_000]

    async def script(ws, subscribe, read, events):
        await subscribe("/tf_static", "/tf")
        await read(0.8)
        for k, t in enumerate(targets):
            await ws.send(_control(0, 2.0, t, f"seek-{k}".encode()))
            await read(0.4)

    events = _serve(script)
    first = next(e for e in events if e[:2] == ("msg", "/tf_static"))
    assert first[2] == LogReader(LOG).start_ns  # at the start: stamped at the start
    for t in targets:
        seeks = [i for i, e in enumerate(events) if e[0] == "state" and e[4]
                 and t <= e[2] < t + 200_000_000]
        assert seeks, f"no state with didSeek at {t}"
        after = [e[2] for e in events[seeks[-1] + 1:] if e[:2] == ("msg", "/tf_static")]
        assert t in after, f"no /tf_static at {t} after the last didSeek state there"


def test_a_pause_sent_before_subscribing_holds_the_playback_paused():
    """docs/view.md: a client that asks for a state before subscribing keeps it."""
    before_play: list[int] = []

    async def script(ws, subscribe, read, events):
        await ws.send(_control(1, 2.0, None, b"pause-0"))
        await read(0.2)
        await subscribe("/tf")
        await read(0.8)  # beyond the first subscription's settle time (0.3 s)
        before_play.append(len(events))
        await ws.send(_control(0, 2.0, None, b"play-1"))
        await read(0.6)

    got = _serve(script)
    replies = {e[5]: e for e in got if e[0] == "state" and e[5]}
    assert replies[b"pause-0"][1] == 1 and replies[b"play-1"][1] == 0
    tf = [i for i, e in enumerate(got) if e[:2] == ("msg", "/tf")]
    assert tf, "no /tf after play"
    assert min(tf) >= before_play[0]  # nothing before the play: the pause held
    assert got[min(tf)][2] < LogReader(LOG).start_ns + 500_000_000  # from the start
