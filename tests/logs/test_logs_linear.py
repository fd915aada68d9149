"""The linear scan (logs/linear.py) yields messages in log-time order, ties in file
order, exactly as a stable sort of what the ``mcap`` stream reader reads, while holding
only the messages that a later one in the file may still precede.

Files are written by the official mcap writer (unchunked and chunked)."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import NonSeekingReader
from mcap.writer import Writer

from hri_tools.logs import LogReader
from hri_tools.logs import linear as lin


def _write(path: Path, times: list[int], *, chunked: bool) -> Path:
    with open(path, "wb") as f:
        w = Writer(f, use_chunking=chunked, chunk_size=512)
        w.start(profile="ros2", library="t")
        s = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        a = w.register_channel("/a", "cdr", s)
        b = w.register_channel("/b", "cdr", s)
        for i, t in enumerate(times):
            w.add_message(a if i % 2 else b, log_time=t, publish_time=t,
                          data=i.to_bytes(4, "little") * 8)
        w.finish()
    return path


def _stable_sorted(path: Path) -> list[tuple[int, bytes]]:
    with open(path, "rb") as f:
        msgs = [(m.log_time, bytes(m.data))
                for _, _, m in NonSeekingReader(f).iter_messages(log_time_order=False)]
    return sorted(msgs, key=lambda x: x[0])


def _held(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    held: list[int] = []
    merge = lin.merge_in_time_order
    monkeypatch.setattr(lin, "merge_in_time_order",
                        lambda msgs, later: merge(msgs, later, on_hold=held.append))
    return held


@pytest.mark.parametrize("chunked", [False, True])
def test_out_of_order_file_reads_as_a_stable_sort(tmp_path: Path, chunked: bool,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    rng = random.Random(5)
    times = [rng.randrange(0, 200) for _ in range(400)]  # shuffled, many ties
    p = _write(tmp_path / "shuffled.mcap", times, chunked=chunked)
    held = _held(monkeypatch)
    with LogReader(p) as r:
        if chunked:
            assert r.index.indexed  # the library's indexed path; force the linear one
            r.linear = lin.scan_linear(p, r.index.size, True)
        got = [(m.log_time, bytes(m.data)) for _, m in r.messages()]
        sub = [(m.log_time, bytes(m.data)) for _, m in r.messages(["/a"], 50, 150)]
    want = _stable_sorted(p)
    assert got == want
    assert sub == [x for x in want if 50 <= x[0] < 150 and int.from_bytes(x[1][:4],
                                                                           "little") % 2]
    assert held  # the heap was used


def test_a_few_messages_out_of_order_hold_only_a_few(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    times = list(range(0, 3000, 10))
    for i in (50, 150, 250):  # three neighbours swapped
        times[i], times[i + 1] = times[i + 1], times[i]
    p = _write(tmp_path / "three.mcap", times, chunked=False)
    held = _held(monkeypatch)
    with LogReader(p) as r:
        assert not r.index.indexed
        got = [(m.log_time, bytes(m.data)) for _, m in r.messages()]
    assert got == _stable_sorted(p)
    assert len(held) == len(times) and max(held) == 2  # never more than the swapped pair


def test_merge_releases_as_soon_as_nothing_later_precedes() -> None:
    class M:
        def __init__(self, t: int) -> None:
            self.log_time = t

    ms = [M(t) for t in (3, 1, 2, 5, 4, 4, 6)]
    later = np.minimum.accumulate(np.array([m.log_time for m in ms])[::-1])[::-1]
    held: list[int] = []
    out = list(lin.merge_in_time_order(iter(ms), later, on_hold=held.append))
    assert [m.log_time for m in out] == [1, 2, 3, 4, 4, 5, 6]
    assert out[3] is ms[4] and out[4] is ms[5]  # ties in file order
    assert held == [1, 2, 2, 1, 2, 2, 1]  # held after each push, before releasing
