"""The compiled chunk scan finds the messages the per-message reader finds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hri_tools.logs import LogReader
from hri_tools.logs import frames as frames_mod
from hri_tools.logs import mcap_read as mr
from hri_tools.logs.chunk_scan import group, scan
from hri_tools.logs.errors import LogFormatError

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


@pytest.mark.parametrize("name", ["operator_approach.mcap", "exp2_closed_loop.mcap"])
def test_scan_equals_chunk_messages(name: str) -> None:
    with LogReader(FIXTURES / name) as r:
        for ci in r.index.chunk_indexes[:6]:
            records = r.read_chunk(ci)
            want = mr.chunk_messages(records, r.path, ci.chunk_start_offset)
            buf = np.frombuffer(records, dtype=np.uint8)
            err, ch, _lt, _st, _ln = scan(buf)
            assert err == 0 and len(ch) == len(want) > 0
            got = group(buf, sorted(set(ch.tolist())), r.path, ci.chunk_start_offset)
            for c, g in got.items():
                mine = [m for m in want if m.channel_id == c]
                assert g.log_time.tolist() == [m.log_time for m in mine]
                for i, m in enumerate(mine):
                    assert bytes(g.message(buf, i, c).data) == bytes(m.data)


def test_cut_chunk_is_a_format_error() -> None:
    with LogReader(FIXTURES / "operator_approach.mcap") as r:
        ci = r.index.chunk_indexes[0]
        buf = np.frombuffer(r.read_chunk(ci), dtype=np.uint8)
    assert scan(buf[:-5])[0] > 0
    with pytest.raises(LogFormatError, match="record cut short"):
        group(buf[:-5], [1], Path("x.mcap"), 0)


def test_frames_by_chunk_equal_frames_by_message(monkeypatch: pytest.MonkeyPatch) -> None:
    with LogReader(FIXTURES / "operator_approach.mcap") as r:
        a = list(r.frames(tolerance_ns=5_000_000, start_ns=r.start_ns + 300_000_000))

        def overlapping(*_args: object) -> None:
            raise ValueError("overlapping chunks")

        monkeypatch.setattr(frames_mod, "chunk_groups", overlapping)
        b = list(r.frames(tolerance_ns=5_000_000, start_ns=r.start_ns + 300_000_000))
    assert len(a) == len(b) > 10
    for fa, fb in zip(a, b, strict=True):
        assert (fa.stamp_ns, fa.log_time_ns, fa.matched) == (fb.stamp_ns, fb.log_time_ns,
                                                             fb.matched)
        np.testing.assert_array_equal(fa.depth_mm, fb.depth_mm)
        if fa.matched:
            np.testing.assert_array_equal(fa.joints.position, fb.joints.position)
