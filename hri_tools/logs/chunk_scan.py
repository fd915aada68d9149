"""Every message of a decoded chunk located at once (compiled), grouped by topic.

The ``mcap`` library builds one Python object per message; a topic at 500 Hz makes
that the cost of reading a log. :func:`scan` walks a chunk's records in one
compiled pass and returns, per message, its channel, log time and where its bytes
lie; :func:`group` splits those by topic (all its channels) in log-time order.
Only used on indexed layouts (:attr:`LogReader.compiled`) with chunks that do not
overlap in time; anything else reads through the library (docs/benchmarks.md,
"read", for the measured gain).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.logs import mcap_read as mr
from hri_tools.logs.errors import LogFormatError

if TYPE_CHECKING:
    from hri_tools.logs.reader import LogReader

MESSAGE = 0x05  # the MCAP Message opcode
_HEADER = 22  # channel (2), sequence (4), log time (8), publish time (8)


def _u(buf: NDArray[np.uint8], pos: int, size: int) -> int:
    """Little-endian unsigned integer of ``size`` bytes at ``pos``."""
    v = 0
    for i in range(size - 1, -1, -1):
        v = (v << 8) | np.int64(buf[pos + i])
    return v


def _scan(buf: NDArray[np.uint8]) -> tuple[int, NDArray[np.int64], NDArray[np.int64],
                                           NDArray[np.int64], NDArray[np.int64]]:
    end = buf.shape[0]
    cap = end // (9 + _HEADER) + 1
    ch = np.empty(cap, dtype=np.int64)
    lt = np.empty(cap, dtype=np.int64)
    st = np.empty(cap, dtype=np.int64)
    ln = np.empty(cap, dtype=np.int64)
    n = 0
    pos = 0
    while pos < end:
        if pos + 9 > end:
            return pos + 1, ch[:n], lt[:n], st[:n], ln[:n]
        opcode = buf[pos]
        length = _u(buf, pos + 1, 8)
        body = pos + 9
        if length < 0 or body + length > end:
            return pos + 1, ch[:n], lt[:n], st[:n], ln[:n]
        pos = body + length
        if opcode != MESSAGE:
            continue
        if length < _HEADER:
            return body - 9 + 1, ch[:n], lt[:n], st[:n], ln[:n]
        ch[n] = _u(buf, body, 2)
        lt[n] = _u(buf, body + 6, 8)
        st[n] = body + _HEADER
        ln[n] = length - _HEADER
        n += 1
    return 0, ch[:n], lt[:n], st[:n], ln[:n]


_compiled: dict[str, object] = {}


def scan(buf: NDArray[np.uint8]) -> tuple[int, NDArray[np.int64], NDArray[np.int64],
                                          NDArray[np.int64], NDArray[np.int64]]:
    """(error, channel, log time, data start, data length) of every message record;
    error is 0, or 1 + the offset of a record cut short. Compiled on first use (numba
    is imported then, not with the package)."""
    kernel = _compiled.get("scan")
    if kernel is None:
        from numba import njit

        global _u
        _u = njit(cache=True)(_u)  # the kernel below calls the compiled helper
        kernel = _compiled["scan"] = njit(cache=True)(_scan)
    return kernel(buf)  # type: ignore[operator]


@dataclass(frozen=True)
class Group:
    """One topic's messages in a chunk, in log-time order: log times, the (start,
    length) of each message's bytes in ``buf``, and their channels."""

    log_time: NDArray[np.int64]
    start: NDArray[np.int64]
    length: NDArray[np.int64]
    channel: NDArray[np.int64]

    def rows(self, buf: NDArray[np.uint8]) -> NDArray[np.uint8] | None:
        """The messages as rows of one (N, L) array when they are all L bytes long."""
        if len(self.length) == 0 or not bool((self.length == self.length[0]).all()):
            return None
        return buf[self.start[:, None] + np.arange(int(self.length[0]))]

    def message(self, buf: NDArray[np.uint8], i: int) -> mr.RawMessage:
        """Message i as a :class:`mcap_read.RawMessage` (its bytes a view; the
        sequence number and publish time, which no reader here uses, are 0)."""
        a = int(self.start[i])
        return mr.RawMessage(int(self.channel[i]), 0, int(self.log_time[i]), 0,
                             memoryview(buf)[a:a + int(self.length[i])])


def group(buf: NDArray[np.uint8], wanted: dict[str, tuple[int, ...]], path: Path,
          offset: int, start_ns: int | None = None, end_ns: int | None = None
          ) -> dict[str, Group]:
    """The messages of each topic of ``wanted`` (topic -> its channel ids) in a decoded
    chunk, with log time in [start_ns, end_ns), channels merged in log-time order (ties
    in chunk order)."""
    err, ch, lt, st, ln = scan(buf)
    if err:
        raise LogFormatError(f"{path}: chunk at offset {offset}: record cut short")
    keep = np.ones(len(ch), dtype=bool)
    if start_ns is not None:
        keep &= lt >= start_ns
    if end_ns is not None:
        keep &= lt < end_ns
    out = {}
    for topic, ids in wanted.items():
        mine = ch == ids[0] if len(ids) == 1 else np.isin(ch, np.asarray(ids, dtype=np.int64))
        sel = np.flatnonzero(keep & mine)
        if len(sel) > 1 and not bool((np.diff(lt[sel]) >= 0).all()):
            sel = sel[np.argsort(lt[sel], kind="stable")]
        out[topic] = Group(lt[sel], st[sel], ln[sel], ch[sel])
    return out


def chunk_groups(reader: LogReader, topics: list[str], start_ns: int | None,
                 end_ns: int | None
                 ) -> Iterator[tuple[NDArray[np.uint8], dict[str, Group]]] | None:
    """(chunk bytes, groups by topic) of the chunks holding ``topics``, in time order;
    None when the compiled scan does not apply (a layout read linearly, or chunks
    overlapping in time): then read through :meth:`LogReader.messages`."""
    if not reader.compiled:
        return None
    wanted = {t: reader.topic(t).channel_ids for t in topics}
    ids = {c for v in wanted.values() for c in v}
    chunks, overlapping = mr.select_chunks(reader.index, ids, start_ns, end_ns)
    if overlapping:
        return None
    return _iter(reader, chunks, wanted, start_ns, end_ns)


def _iter(reader: LogReader, chunks: list[mr.ChunkIndex], wanted: dict[str, tuple[int, ...]],
          start_ns: int | None, end_ns: int | None
          ) -> Iterator[tuple[NDArray[np.uint8], dict[str, Group]]]:
    for ci in chunks:
        buf = np.frombuffer(reader.read_chunk(ci), dtype=np.uint8)
        yield buf, group(buf, wanted, reader.path, ci.chunk_start_offset, start_ns, end_ns)


def last_message(reader: LogReader, topic: str) -> Any | None:
    """The last message (log time) of ``topic``, reading only the messages from the
    latest start among the chunks that end last (indexed), or from its last log time
    (linear)."""
    info = reader.topic(topic)
    if reader.linear is not None:
        lin = reader.linear
        mine = np.isin(lin.channel, np.asarray(info.channel_ids, dtype=np.int64))
        if not mine.any():
            return None
        start = int(lin.log_time[mine].max())
    else:
        ids = set(info.channel_ids)
        mine = [ci for ci in reader.index.chunk_indexes
                if not ci.message_index_offsets or ids.intersection(ci.message_index_offsets)]
        if not mine:
            return None
        tail = max(ci.message_end_time for ci in mine)
        start = min(ci.message_start_time for ci in mine if ci.message_end_time >= tail)
    last = None
    for _, m in reader.messages([topic], start_ns=start):
        last = m
    return last
