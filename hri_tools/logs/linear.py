"""A log read by a linear scan of its data section, with the ``mcap`` stream reader.

Used when the summary cannot be trusted alone (:mod:`layout`): no summary, no
statistics, channels missing from it, unindexed chunks, messages outside chunks.
:func:`scan_linear` makes one pass (``mcap.stream_reader.StreamReader``) and keeps,
per message in file order, its channel, log time and size; :func:`iter_linear`
yields the messages of some channels in log-time order (ties in file order),
streaming through a heap that holds only the messages a later one may still precede
(none when the file already has them in order).

Chunks are decompressed here within their declared size (:mod:`chunk_data`: the
library's ``breakup_chunk`` would inflate an lz4 chunk without limit), then split
into records by the library.
"""

from __future__ import annotations

import dataclasses
import heapq
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.records import Attachment, Channel, Chunk, Message, Metadata, Schema

from hri_tools.logs.chunk_data import decompress
from hri_tools.logs.errors import LogFormatError
from hri_tools.logs.layout import LIBRARY_ERRORS, BoundedFile
from hri_tools.logs.validate import MAX_RECORD_BYTES


@dataclass
class LinearIndex:
    """What one pass over the data section found: records, and per message (file
    order) its channel, log time (ns) and data size (bytes)."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: int = 0
    chunks: int = 0
    compression: set[str] = field(default_factory=set)
    channel: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    log_time: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    size: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))


def _chunk_records(chunk: Chunk, path: Path, validate_crcs: bool
                   ) -> list[Schema | Channel | Message]:
    """The records of ``chunk``, decompressed within its declared size
    (:func:`chunk_data.decompress`), then split by the library."""
    from mcap.stream_reader import breakup_chunk

    where = f"{path}: chunk of log times [{chunk.message_start_time}, " \
            f"{chunk.message_end_time}] ns"
    data = decompress(chunk.data, chunk.compression, chunk.uncompressed_size, where)
    plain = dataclasses.replace(chunk, compression="", data=bytes(data))
    return breakup_chunk(plain, validate_crc=validate_crcs)  # type: ignore[return-value]


def records(path: Path, size: int, validate_crcs: bool
            ) -> Iterator[Schema | Channel | Message | Metadata | Attachment]:
    """Schema, Channel, Message, Metadata and Attachment records in file order (the
    contents of chunks in place); a bad record raises LogFormatError."""
    from mcap.exceptions import McapError
    from mcap.stream_reader import StreamReader

    try:
        with open(path, "rb") as f:
            reader = StreamReader(BoundedFile(f, size), emit_chunks=True,
                                  validate_crcs=validate_crcs,
                                  record_size_limit=min(MAX_RECORD_BYTES, size))
            for rec in reader.records:
                if isinstance(rec, Chunk):
                    yield rec  # type: ignore[misc]
                    yield from _chunk_records(rec, path, validate_crcs)
                elif isinstance(rec, Schema | Channel | Message | Metadata | Attachment):
                    yield rec
    except LogFormatError:
        raise
    except (McapError, *LIBRARY_ERRORS) as exc:
        raise LogFormatError(f"{path}: data section unreadable ({type(exc).__name__}: "
                             f"{exc})") from None
    except zstandard_error() as exc:
        raise LogFormatError(f"{path}: chunk cannot be decompressed ({exc})") from None


def zstandard_error() -> type[BaseException]:
    """zstandard's error class."""
    import zstandard

    return zstandard.ZstdError


def scan_linear(path: Path, size: int, validate_crcs: bool) -> LinearIndex:
    """One pass over the data section (module doc)."""
    out = LinearIndex()
    ch: list[int] = []
    lt: list[int] = []
    sz: list[int] = []
    for rec in records(path, size, validate_crcs):
        if isinstance(rec, Message):
            if rec.channel_id not in out.channels:
                raise LogFormatError(f"{path}: message at log time {rec.log_time} ns on "
                                     f"channel {rec.channel_id}, never defined")
            ch.append(rec.channel_id)
            lt.append(rec.log_time)
            sz.append(len(rec.data))
        elif isinstance(rec, Channel):
            if rec.schema_id != 0 and rec.schema_id not in out.schemas:
                raise LogFormatError(f"{path}: channel {rec.topic} refers to schema "
                                     f"{rec.schema_id}, never defined")
            out.channels.setdefault(rec.id, rec)
        elif isinstance(rec, Schema):
            out.schemas.setdefault(rec.id, rec)
        elif isinstance(rec, Metadata):
            out.metadata.append(rec)
        elif isinstance(rec, Attachment):
            out.attachments += 1
        elif isinstance(rec, Chunk):
            out.chunks += 1
            out.compression.add(rec.compression or "none")
    out.channel = np.array(ch, dtype=np.int64)
    out.log_time = np.array(lt, dtype=np.int64)
    out.size = np.array(sz, dtype=np.int64)
    return out


def iter_linear(path: Path, size: int, index: LinearIndex, channels: set[int] | None,
                start_ns: int | None, end_ns: int | None, validate_crcs: bool
                ) -> Iterator[Message]:
    """Messages of ``channels`` (all if None) with log time in [start_ns, end_ns), in
    log-time order (ties in file order)."""
    sel = np.ones(len(index.channel), dtype=bool)
    if channels is not None:
        sel &= np.isin(index.channel, np.array(sorted(channels), dtype=np.int64))
    if start_ns is not None:
        sel &= index.log_time >= start_ns
    if end_ns is not None:
        sel &= index.log_time < end_ns
    if not sel.any():
        return
    times = index.log_time[sel]
    # suffix minimum: the earliest log time among the selected messages still to come
    later_min = np.minimum.accumulate(times[::-1])[::-1]

    def wanted() -> Iterator[Message]:
        for rec in records(path, size, validate_crcs):
            if not isinstance(rec, Message):
                continue
            if channels is not None and rec.channel_id not in channels:
                continue
            if (start_ns is not None and rec.log_time < start_ns) or \
                    (end_ns is not None and rec.log_time >= end_ns):
                continue
            yield rec

    yield from merge_in_time_order(wanted(), later_min)


def merge_in_time_order(messages: Iterator[Message], later_min: np.ndarray,
                        on_hold: Callable[[int], None] | None = None) -> Iterator[Message]:
    """``messages`` (file order) in log-time order, ties in file order, holding only
    those that a later message may still precede: message i is released once every
    message from i on has a log time >= its own (``later_min[k]``: the smallest log time
    among messages k, k+1, ...). ``on_hold``: called with the held count (tests)."""
    heap: list[tuple[int, int, Message]] = []
    n = len(later_min)
    for k, m in enumerate(messages):
        heapq.heappush(heap, (m.log_time, k, m))
        nxt = int(later_min[k + 1]) if k + 1 < n else None
        if on_hold is not None:
            on_hold(len(heap))
        while heap and (nxt is None or heap[0][0] <= nxt):
            yield heapq.heappop(heap)[2]
    while heap:
        yield heapq.heappop(heap)[2]
