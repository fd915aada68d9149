"""Low-level MCAP reading: summary/index, chunks, messages as zero-copy views.

The summary section is parsed with the ``mcap`` package's record classes;
chunks are read, checked and decompressed here, and their records walked with
:func:`struct.unpack_from`, so a message's data is a :class:`memoryview` into
the decompressed chunk (no copy). Every failure raises
:class:`~hri_tools.logs.errors.LogFormatError` naming the file and offset.
"""

from __future__ import annotations

import heapq
import io
import struct
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
)

from hri_tools.logs.errors import LogFormatError

MAGIC = b"\x89MCAP0\r\n"
FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")  # channel, sequence, log_time, publish_time
_CHUNK = struct.Struct("<QQQI")  # start, end, uncompressed size, crc
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
RECOVER_HINT = "run `hri doctor LOG --recover OUT` to save what can be read"


@dataclass
class RawMessage:
    """One message: channel, times (ns), sequence, and its CDR bytes (a view)."""

    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: memoryview


@dataclass
class McapIndex:
    """What the summary section of an MCAP file says."""

    path: Path
    size: int
    header: Header
    footer: Footer
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    statistics: Statistics | None = None
    chunk_indexes: list[ChunkIndex] = field(default_factory=list)
    metadata_indexes: list[MetadataIndex] = field(default_factory=list)


def check_magic(f: BinaryIO, path: Path) -> int:
    """Check the leading magic; returns the file size."""
    size = f.seek(0, io.SEEK_END)
    f.seek(0)
    if f.read(8) != MAGIC:
        raise LogFormatError(f"{path}: not an MCAP file (bad magic)")
    return size


def read_header(f: BinaryIO, path: Path) -> Header:
    """The Header record right after the magic."""
    f.seek(8)
    head = f.read(9)
    if len(head) < 9:
        raise LogFormatError(f"{path}: truncated inside the MCAP header")
    opcode, length = _REC.unpack(head)
    body = f.read(length)
    if opcode != Opcode.HEADER or len(body) < length:
        raise LogFormatError(f"{path}: MCAP header record missing or cut short")
    return parse_record(Opcode.HEADER, body, path)


_RECORD_CLASSES = {Opcode.HEADER: Header, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
                   Opcode.STATISTICS: Statistics, Opcode.CHUNK_INDEX: ChunkIndex,
                   Opcode.METADATA_INDEX: MetadataIndex, Opcode.METADATA: Metadata}


def parse_record(opcode: int, body: bytes | memoryview, path: Path):  # type: ignore[no-untyped-def]
    """Parse one record body with the ``mcap`` record class of ``opcode`` (None if unknown)."""
    cls = _RECORD_CLASSES.get(opcode)
    if cls is None:
        return None
    try:
        return cls.read(ReadDataStream(io.BytesIO(bytes(body))))
    except (McapError, ValueError, struct.error, UnicodeDecodeError) as exc:
        raise LogFormatError(f"{path}: bad {cls.__name__} record: {exc}") from None


def read_index(f: BinaryIO, path: Path) -> McapIndex:
    """Header, footer and summary of a complete MCAP file (footer CRC checked)."""
    size = check_magic(f, path)
    header = read_header(f, path)
    if size < 8 + FOOTER_RECORD_SIZE + 8:
        raise LogFormatError(f"{path}: truncated (no footer); {RECOVER_HINT}")
    f.seek(size - 8 - FOOTER_RECORD_SIZE)
    tail = f.read(FOOTER_RECORD_SIZE + 8)
    if tail[-8:] != MAGIC or tail[0] != Opcode.FOOTER:
        raise LogFormatError(f"{path}: truncated (no footer); {RECOVER_HINT}")
    summary_start, offset_start, summary_crc = struct.unpack_from("<QQI", tail, 9)
    footer = Footer(summary_start=summary_start, summary_offset_start=offset_start,
                    summary_crc=summary_crc)
    index = McapIndex(path=path, size=size, header=header, footer=footer)
    if summary_start == 0:
        raise LogFormatError(f"{path}: MCAP file without a summary section; {RECOVER_HINT}")
    footer_pos = size - 8 - FOOTER_RECORD_SIZE
    if not 8 < summary_start <= footer_pos:
        raise LogFormatError(f"{path}: footer points outside the file; {RECOVER_HINT}")
    f.seek(summary_start)
    summary = f.read(footer_pos - summary_start)
    if summary_crc != 0:
        crc = zlib.crc32(summary)
        crc = zlib.crc32(tail[:1 + 8 + 16], crc)
        if crc != summary_crc:
            raise LogFormatError(f"{path}: summary section CRC mismatch; {RECOVER_HINT}")
    try:
        for opcode, body in iter_records(summary, path, summary_start):
            record = parse_record(opcode, body, path)
            if isinstance(record, Schema):
                index.schemas[record.id] = record
            elif isinstance(record, Channel):
                index.channels[record.id] = record
            elif isinstance(record, Statistics):
                index.statistics = record
            elif isinstance(record, ChunkIndex):
                index.chunk_indexes.append(record)
            elif isinstance(record, MetadataIndex):
                index.metadata_indexes.append(record)
    except LogFormatError as exc:
        raise LogFormatError(f"bad summary section: {exc}; {RECOVER_HINT}") from None
    for ci in index.chunk_indexes:
        if ci.chunk_start_offset + ci.chunk_length > summary_start:
            raise LogFormatError(f"{path}: chunk index points past the data section")
    index.chunk_indexes.sort(key=lambda ci: ci.chunk_start_offset)
    return index


def read_metadata(f: BinaryIO, index: McapIndex) -> list[Metadata]:
    """Every Metadata record listed in the summary, in file order."""
    out = []
    for mi in sorted(index.metadata_indexes, key=lambda m: m.offset):
        f.seek(mi.offset)
        raw = f.read(mi.length)
        if len(raw) < 9 or raw[0] != Opcode.METADATA:
            raise LogFormatError(f"{index.path}: metadata index at {mi.offset} is wrong")
        out.append(parse_record(Opcode.METADATA, raw[9:], index.path))
    return out


def zstd_has_checksum(data: memoryview | bytes) -> bool:
    """True if ``data`` starts a zstd frame carrying a content checksum (XXH64), which
    zstd itself verifies while decompressing (frame header descriptor bit 2)."""
    return len(data) >= 5 and bytes(data[:4]) == b"\x28\xb5\x2f\xfd" and bool(data[4] & 0x04)


class ChunkDecoder:
    """Decompress chunk bodies (zstd, lz4, none), checking their integrity.

    ``validate_crcs``: True checks every chunk's CRC32; False none; None (auto)
    checks the CRC32 unless the chunk is a zstd frame with its own content
    checksum, which decompression verifies (as the hri writer produces).
    """

    def __init__(self, path: Path, validate_crcs: bool | None = True) -> None:
        self.path = path
        self.validate_crcs = validate_crcs
        self._zstd = None

    def decode(self, body: bytes | memoryview, offset: int) -> bytes | memoryview:
        """Records of the chunk whose body (after opcode and length) is ``body``."""
        view = memoryview(body)
        try:
            _start, _end, usize, crc = _CHUNK.unpack_from(view, 0)
            (n,) = _U32.unpack_from(view, 28)
            compression = bytes(view[32:32 + n]).decode()
            (clen,) = _U64.unpack_from(view, 32 + n)
        except (struct.error, UnicodeDecodeError):
            raise LogFormatError(f"{self.path}: chunk at offset {offset} is cut short") from None
        data = view[40 + n:40 + n + clen]
        if data.nbytes < clen:
            raise LogFormatError(f"{self.path}: chunk at offset {offset} is cut short")
        try:
            if compression == "zstd":
                if self._zstd is None:
                    import zstandard

                    self._zstd = zstandard.ZstdDecompressor()
                records = self._zstd.decompress(data, max_output_size=usize)
            elif compression == "lz4":
                import lz4.frame

                records = lz4.frame.decompress(data)
            elif compression == "":
                records = data
            else:
                raise LogFormatError(f"{self.path}: chunk at offset {offset}: unknown "
                                     f"compression {compression!r}")
        except LogFormatError:
            raise
        except Exception as exc:
            raise LogFormatError(f"{self.path}: chunk at offset {offset}: cannot decompress "
                                 f"({exc})") from None
        if len(records) != usize:
            raise LogFormatError(f"{self.path}: chunk at offset {offset}: size mismatch")
        check = self.validate_crcs
        if check is None:
            check = not (compression == "zstd" and zstd_has_checksum(data))
        if check and crc != 0 and zlib.crc32(records) != crc:
            raise LogFormatError(f"{self.path}: chunk at offset {offset}: CRC mismatch "
                                 "(corrupt data)")
        return records


def read_chunk(f: BinaryIO, ci: ChunkIndex, decoder: ChunkDecoder) -> bytes | memoryview:
    """Read and decode the chunk ``ci`` points to."""
    f.seek(ci.chunk_start_offset)
    raw = f.read(ci.chunk_length)
    if len(raw) < 9 or raw[0] != Opcode.CHUNK:
        raise LogFormatError(f"{decoder.path}: no chunk at offset {ci.chunk_start_offset}")
    return decoder.decode(memoryview(raw)[9:], ci.chunk_start_offset)


def iter_records(records: bytes | memoryview, path: Path, offset: int
                 ) -> Iterator[tuple[int, memoryview]]:
    """(opcode, body view) of each record in a decoded chunk."""
    view = memoryview(records)
    pos, end = 0, view.nbytes
    while pos < end:
        if pos + 9 > end:
            raise LogFormatError(f"{path}: chunk at offset {offset}: record cut short")
        opcode, length = _REC.unpack_from(view, pos)
        pos += 9
        if pos + length > end:
            raise LogFormatError(f"{path}: chunk at offset {offset}: record cut short")
        yield opcode, view[pos:pos + length]
        pos += length


def chunk_messages(records: bytes | memoryview, path: Path, offset: int,
                   channels: set[int] | None = None) -> list[RawMessage]:
    """Messages of a decoded chunk (only ``channels`` if given), sorted by log time."""
    view = memoryview(records)
    out: list[RawMessage] = []
    pos, end = 0, view.nbytes
    unpack_rec, unpack_msg = _REC.unpack_from, _MSG.unpack_from
    while pos < end:
        if pos + 9 > end:
            raise LogFormatError(f"{path}: chunk at offset {offset}: record cut short")
        opcode, length = unpack_rec(view, pos)
        body = pos + 9
        pos = body + length
        if pos > end:
            raise LogFormatError(f"{path}: chunk at offset {offset}: record cut short")
        if opcode != Opcode.MESSAGE:
            continue
        if length < 22:
            raise LogFormatError(f"{path}: chunk at offset {offset}: message cut short")
        channel, seq, log_time, pub = unpack_msg(view, body)
        if channels is not None and channel not in channels:
            continue
        out.append(RawMessage(channel, seq, log_time, pub, view[body + 22:pos]))
    if any(out[i].log_time > out[i + 1].log_time for i in range(len(out) - 1)):
        out.sort(key=lambda m: m.log_time)
    return out


def select_chunks(index: McapIndex, wanted: set[int] | None, start_ns: int | None,
                  end_ns: int | None) -> tuple[list[ChunkIndex], bool]:
    """The chunks that may hold messages of ``wanted`` channels in [start_ns, end_ns),
    in time order, and whether any two of them overlap in time."""
    chunks = []
    for ci in index.chunk_indexes:
        if start_ns is not None and ci.message_end_time < start_ns:
            continue
        if end_ns is not None and ci.message_start_time >= end_ns:
            continue
        if wanted is not None and ci.message_index_offsets and \
                not wanted.intersection(ci.message_index_offsets):
            continue
        chunks.append(ci)
    chunks.sort(key=lambda ci: (ci.message_start_time, ci.chunk_start_offset))
    overlapping = any(chunks[i].message_end_time > chunks[i + 1].message_start_time
                      for i in range(len(chunks) - 1))
    return chunks, overlapping


def iter_messages(f: BinaryIO, index: McapIndex, decoder: ChunkDecoder,
                  channels: Iterable[int] | None = None, start_ns: int | None = None,
                  end_ns: int | None = None) -> Iterator[RawMessage]:
    """Messages in log-time order (ties in file order), start inclusive, end exclusive."""
    wanted = None if channels is None else set(channels)
    chunks, overlapping = select_chunks(index, wanted, start_ns, end_ns)

    def keep(m: RawMessage) -> bool:
        return (start_ns is None or m.log_time >= start_ns) and \
            (end_ns is None or m.log_time < end_ns)

    if not overlapping:
        for ci in chunks:
            records = read_chunk(f, ci, decoder)
            for m in chunk_messages(records, index.path, ci.chunk_start_offset, wanted):
                if keep(m):
                    yield m
        return
    # chunks overlap in time: merge lazily, loading a chunk when its start comes up
    heap: list[tuple[int, int, int, object]] = [
        (ci.message_start_time, k, -1, ci) for k, ci in enumerate(chunks)]
    heapq.heapify(heap)
    while heap:
        _t, k, i, item = heapq.heappop(heap)
        if i < 0:
            assert isinstance(item, ChunkIndex)
            records = read_chunk(f, item, decoder)
            msgs = chunk_messages(records, index.path, item.chunk_start_offset, wanted)
            for j, m in enumerate(msgs):
                heapq.heappush(heap, (m.log_time, k, j, m))
        else:
            assert isinstance(item, RawMessage)
            if keep(item):
                yield item


def read_message_indexes(f: BinaryIO, index: McapIndex) -> dict[int, list[tuple[int, int]]]:
    """Per channel, (log_time, uncompressed size) of every message, from the MessageIndex
    records after each chunk (no decompression); channels of chunks without them are absent."""
    out: dict[int, list[tuple[int, int]]] = {}
    for ci in index.chunk_indexes:
        if ci.message_index_length == 0:
            continue
        f.seek(ci.chunk_start_offset + ci.chunk_length)
        raw = f.read(ci.message_index_length)
        entries: list[tuple[int, int, int]] = []  # offset, channel, log_time
        for opcode, body in iter_records(raw, index.path, ci.chunk_start_offset):
            if opcode != Opcode.MESSAGE_INDEX or body.nbytes < 6:
                continue
            channel = struct.unpack_from("<H", body, 0)[0]
            (n,) = _U32.unpack_from(body, 2)
            pairs = struct.unpack_from(f"<{n // 8}Q", body, 6)
            entries.extend((pairs[k + 1], channel, pairs[k]) for k in range(0, len(pairs), 2))
        entries.sort()
        for k, (offset, channel, log_time) in enumerate(entries):
            nxt = entries[k + 1][0] if k + 1 < len(entries) else ci.uncompressed_size
            out.setdefault(channel, []).append((log_time, nxt - offset))
    return out
