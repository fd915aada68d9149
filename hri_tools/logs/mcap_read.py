"""The compiled-path helpers of the indexed reader: chunks and message indexes.

Used only on logs whose summary is complete (:mod:`layout`), by the chunk scan of
:mod:`chunk_scan` (depth frames, joint-state blocks) and by ``hri info``. A
chunk is read, its declared sizes checked against the caps of :mod:`validate`,
decompressed and CRC-checked here; its messages are then located by
:func:`chunk_scan.scan`. Everything else reads through the ``mcap`` library
(:mod:`reader`, :mod:`linear`). Every failure raises
:class:`~hri_tools.logs.errors.LogFormatError` naming the file and offset.
"""

from __future__ import annotations

import io
import itertools
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, ChunkIndex, Header, Metadata, Schema

from hri_tools.logs.chunk_data import decompress
from hri_tools.logs.errors import LogFormatError
from hri_tools.logs.layout import (
    LIBRARY_ERRORS,
    MAGIC,
    RECOVER_HINT,
    check_magic,
    read_header,
)

if TYPE_CHECKING:
    from hri_tools.logs.layout import Layout

__all__ = [
    "MAGIC",
    "RECOVER_HINT",
    "ChunkDecoder",
    "RawMessage",
    "check_magic",
    "iter_records",
    "message_index_times",
    "parse_record",
    "read_chunk",
    "read_header",
    "select_chunks",
]

_REC = struct.Struct("<BQ")
_CHUNK = struct.Struct("<QQQI")  # start, end, uncompressed size, crc
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_RECORD_CLASSES = {Opcode.HEADER: Header, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
                   Opcode.METADATA: Metadata, Opcode.ATTACHMENT: Attachment}


@dataclass
class RawMessage:
    """One message: channel, times (ns), sequence, and its CDR bytes (a view)."""

    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: memoryview


def parse_record(opcode: int, body: bytes | memoryview, path: Path):  # type: ignore[no-untyped-def]
    """Parse one record body with the ``mcap`` record class of ``opcode`` (None if unknown)."""
    cls = _RECORD_CLASSES.get(opcode)
    if cls is None:
        return None
    try:
        return cls.read(ReadDataStream(io.BytesIO(bytes(body))))
    except (McapError, *LIBRARY_ERRORS) as exc:
        raise LogFormatError(f"{path}: bad {cls.__name__} record: {exc}") from None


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
        where = f"{self.path}: chunk at offset {offset}"
        if compression == "zstd" and self._zstd is None:
            import zstandard

            self._zstd = zstandard.ZstdDecompressor()
        records = decompress(data, compression, usize, where, self._zstd)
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


def select_chunks(index: Layout, wanted: set[int] | None, start_ns: int | None,
                  end_ns: int | None) -> tuple[list[ChunkIndex], bool]:
    """The chunks that may hold messages of ``wanted`` channels in [start_ns, end_ns),
    in time order, and whether reading them in that order could differ from the
    library's order (log time, ties in file order): two of them overlap in time, or
    one ends at the time the next starts while lying later in the file. (Chunks that
    touch in file order are fine, and every hri log has them: the compiled path
    stays in use.)"""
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
    overlapping = any(a.message_end_time > b.message_start_time
                      or (a.message_end_time == b.message_start_time
                          and a.chunk_start_offset > b.chunk_start_offset)
                      for a, b in itertools.pairwise(chunks))
    return chunks, overlapping


#: A Message record's bytes before its data: opcode, record length, channel id,
#: sequence, log time, publish time (1 + 8 + 2 + 4 + 8 + 8).
MESSAGE_HEADER_BYTES = 31


def message_index_times(f: BinaryIO, index: Layout
                        ) -> dict[int, tuple[np.ndarray, np.ndarray]] | None:
    """Per channel, the log times (ns) and data sizes (bytes) of its messages, from the
    MessageIndex records after each chunk (no decompression); None when a chunk has
    none (then only reading the messages tells).

    A message's size is its record's span in the chunk (to the next message, or the
    chunk's end) less the record's 31 bytes of header (:data:`MESSAGE_HEADER_BYTES`):
    its data exactly, unless a Schema or Channel record lies between it and the next
    message (writers put one before a channel's first message), which then counts
    with it."""
    times: dict[int, list[np.ndarray]] = {}
    sizes: dict[int, list[np.ndarray]] = {}
    for ci in index.chunk_indexes:
        if ci.message_index_length == 0 or not ci.message_index_offsets:
            return None
        f.seek(ci.chunk_start_offset + ci.chunk_length)
        raw = f.read(ci.message_index_length)
        per: list[tuple[int, np.ndarray]] = []
        for opcode, body in iter_records(raw, index.path, ci.chunk_start_offset):
            if opcode != Opcode.MESSAGE_INDEX or body.nbytes < 6:
                continue
            channel = struct.unpack_from("<H", body, 0)[0]
            (n,) = _U32.unpack_from(body, 2)
            if n % 16 or 6 + n > body.nbytes:
                raise LogFormatError(f"{index.path}: bad message index after the chunk at "
                                     f"offset {ci.chunk_start_offset}")
            per.append((channel, np.frombuffer(body[6:6 + n], dtype="<u8").reshape(-1, 2)
                        .astype(np.int64)))
        if not per:
            return None
        starts = np.concatenate([p[:, 1] for _, p in per])
        offsets = np.sort(np.concatenate([starts, [ci.uncompressed_size]]))
        # each message a whole record inside the chunk, none at another's offset
        if starts.size and (starts.min() < 0
                            or starts.max() > ci.uncompressed_size - MESSAGE_HEADER_BYTES
                            or np.diff(offsets).min() < MESSAGE_HEADER_BYTES):
            raise LogFormatError(f"{index.path}: bad message index after the chunk at offset "
                                 f"{ci.chunk_start_offset}: a message offset is outside the "
                                 "chunk or within another message's record")
        stamps = np.concatenate([p[:, 0] for _, p in per])  # u64 past 2^63: negative here
        if stamps.size and (stamps.min() < ci.message_start_time
                            or stamps.max() > ci.message_end_time):
            raise LogFormatError(f"{index.path}: bad message index after the chunk at offset "
                                 f"{ci.chunk_start_offset}: a message log time outside the "
                                 f"chunk's [{ci.message_start_time}, {ci.message_end_time}] ns")
        for channel, p in per:
            nxt = offsets[np.searchsorted(offsets, p[:, 1], side="right")]
            times.setdefault(channel, []).append(p[:, 0])
            sizes.setdefault(channel, []).append(nxt - p[:, 1] - MESSAGE_HEADER_BYTES)
    return {c: (np.concatenate(times[c]), np.concatenate(sizes[c])) for c in times}
