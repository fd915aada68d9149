"""The compiled chunk scan finds the messages the mcap library finds, topic by topic."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from hri_tools.logs import LogReader
from hri_tools.logs import frames as frames_mod
from hri_tools.logs.chunk_scan import group, scan
from hri_tools.logs.errors import LogFormatError

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


@pytest.mark.parametrize("name", ["operator_approach.mcap", "exp2_closed_loop.mcap"])
def test_scan_equals_the_library(name: str) -> None:
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    with open(FIXTURES / name, "rb") as f:
        chunks = [rec for rec in StreamReader(f, emit_chunks=True).records
                  if isinstance(rec, Chunk)][:6]
    with LogReader(FIXTURES / name) as r:
        assert r.compiled
        topics = {t: info.channel_ids for t, info in r.topics.items()}
        for ci, chunk in zip(r.index.chunk_indexes[:6], chunks, strict=True):
            want = [m for m in breakup_chunk(chunk) if isinstance(m, Message)]
            buf = np.frombuffer(r.read_chunk(ci), dtype=np.uint8)
            err, ch, _lt, _st, _ln = scan(buf)
            assert err == 0 and len(ch) == len(want) > 0
            got = group(buf, topics, r.path, ci.chunk_start_offset)
            for topic, g in got.items():
                mine = sorted((m for m in want if m.channel_id in topics[topic]),
                              key=lambda m: m.log_time)
                assert g.log_time.tolist() == [m.log_time for m in mine]
                for i, m in enumerate(mine):
                    assert bytes(g.message(buf, i).data) == m.data


def test_cut_chunk_is_a_format_error() -> None:
    with LogReader(FIXTURES / "operator_approach.mcap") as r:
        ci = r.index.chunk_indexes[0]
        buf = np.frombuffer(r.read_chunk(ci), dtype=np.uint8)
    assert scan(buf[:-5])[0] > 0
    with pytest.raises(LogFormatError, match="record cut short"):
        group(buf[:-5], {"/joint_states": (1,)}, Path("x.mcap"), 0)


def test_frames_by_chunk_equal_frames_through_the_library(
        monkeypatch: pytest.MonkeyPatch) -> None:
    path = FIXTURES / "operator_approach.mcap"
    with LogReader(path) as r:
        a = list(r.frames(tolerance_ns=5_000_000, start_ns=r.start_ns + 300_000_000))
        alone = list(r.frames(joints_topic=None))
    with LogReader(path, compiled=False) as r:
        assert not r.compiled
        b = list(r.frames(tolerance_ns=5_000_000, start_ns=r.start_ns + 300_000_000))
        alone_lib = list(r.frames(joints_topic=None))
    monkeypatch.setattr(frames_mod, "chunk_groups", lambda *_a: None)
    with LogReader(path) as r:  # the library path of the message-by-message matcher
        c = list(r.frames(tolerance_ns=5_000_000, start_ns=r.start_ns + 300_000_000))
    assert [f.log_time_ns for f in c] == [f.log_time_ns for f in a]
    assert [(f.stamp_ns, f.log_time_ns) for f in alone] == \
        [(f.stamp_ns, f.log_time_ns) for f in alone_lib]
    for fa, fb in zip(alone, alone_lib, strict=True):
        np.testing.assert_array_equal(fa.depth_mm, fb.depth_mm)
    with open(path, "rb") as f:
        depth = [m.log_time for _, _, m in make_reader(f).iter_messages(
            topics=["/camera/depth/image_raw"]) if m.log_time >= a[0].log_time_ns]
    assert [fa.log_time_ns for fa in a] == depth
    assert len(a) == len(b) > 10
    for fa, fb in zip(a, b, strict=True):
        assert (fa.stamp_ns, fa.log_time_ns, fa.matched) == (fb.stamp_ns, fb.log_time_ns,
                                                             fb.matched)
        np.testing.assert_array_equal(fa.depth_mm, fb.depth_mm)
        if fa.matched:
            np.testing.assert_array_equal(fa.joints.position, fb.joints.position)


@pytest.mark.parametrize("name", ["exp1_closed_loop.mcap", "static_obstacles.mcap"])
def test_touching_chunks_in_file_order_keep_the_compiled_path(name: str) -> None:
    from hri_tools.logs import mcap_read as mr
    from hri_tools.logs.chunk_scan import chunk_groups

    with LogReader(FIXTURES / name) as r:
        cis = sorted(r.index.chunk_indexes, key=lambda c: c.message_start_time)
        assert any(a.message_end_time == b.message_start_time
                   for a, b in itertools.pairwise(cis))  # hri logs' chunks touch
        assert not mr.select_chunks(r.index, None, None, None)[1]
        assert chunk_groups(r, ["/camera/depth/image_raw"], None, None) is not None


def test_touching_chunks_against_file_order_leave_it_to_the_library(tmp_path: Path) -> None:
    """Chunk 1 holds log times [10, 20], chunk 2 (later in the file) [0, 10]: in time
    order chunk 2 comes first, but the library puts chunk 1's t=10 messages first."""
    from mcap.writer import Writer

    from hri_tools.logs import mcap_read as mr
    from hri_tools.logs.chunk_scan import chunk_groups

    p = tmp_path / "touch.mcap"
    with open(p, "wb") as f:
        w = Writer(f, chunk_size=1 << 20)
        w.start(profile="ros2", library="t")
        s = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        c = w.register_channel("/a", "cdr", s)
        for t in (10, 20):
            w.add_message(c, log_time=t, publish_time=t, data=bytes([t]))
        w._Writer__finalize_chunk()  # a chunk boundary exactly here (private API)
        for t in (0, 10):
            w.add_message(c, log_time=t, publish_time=t, data=bytes([100 + t]))
        w.finish()
    with LogReader(p) as r:
        assert len(r.index.chunk_indexes) == 2
        assert mr.select_chunks(r.index, None, None, None)[1]
        assert chunk_groups(r, ["/a"], None, None) is None
        got = [bytes(m.data) for _, m in r.messages()]
    with open(p, "rb") as f:
        want = [bytes(m.data) for _, _, m in make_reader(f).iter_messages(log_time_order=True)]
    assert got == want == [bytes([100]), bytes([10]), bytes([110]), bytes([20])]
