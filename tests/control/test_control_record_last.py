"""``RecordLog.last``: the latest cycle, over single records and compiled blocks, with
empty blocks skipped (checked against ``stacked()``, the whole log's last row)."""

from __future__ import annotations

import numpy as np

from hri_tools.control.record import CycleRecord, RecordLayout, RecordLog


def _row(layout: RecordLayout, t: float) -> np.ndarray:
    row = np.arange(layout.size, dtype=float) + t
    row[layout.slices["t"]] = t
    return row


def test_empty_log_has_no_last():
    assert RecordLog(RecordLayout(3, 2)).last() is None


def test_last_is_the_latest_row_and_a_copy():
    layout = RecordLayout(3, 2)
    log = RecordLog(layout)
    log.append(CycleRecord(_row(layout, 0.0), layout, "first"))
    assert log.last().t == 0.0 and log.last().message == "first"
    block = np.stack([_row(layout, 0.002), _row(layout, 0.004)])
    log.extend(block)
    last = log.last()
    assert last.t == 0.004 and last.message == ""
    np.testing.assert_array_equal(last.row, block[-1])
    assert log.stacked()["t"][-1] == last.t
    assert not np.shares_memory(last.row, block)


def test_empty_blocks_are_skipped():
    """A compiled run of zero cycles leaves an empty block last: the row before it."""
    layout = RecordLayout(3, 2)
    log = RecordLog(layout)
    log.extend(np.stack([_row(layout, 0.002)]))
    log.append(CycleRecord(_row(layout, 0.004), layout, "stopped"))
    log.extend(np.zeros((0, layout.size)))
    last = log.last()
    assert last is not None and last.t == 0.004 and last.message == "stopped"
    assert log.stacked()["t"][-1] == last.t and len(log) == 2
