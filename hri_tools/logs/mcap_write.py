"""A chunked MCAP writer built for throughput and crash safety.

Record layout follows the MCAP specification (https://mcap.dev/spec); the
summary section is serialised with the record classes of the ``mcap`` package.
Differences from ``mcap.writer.Writer`` that matter here:

* a message's payload is copied once, straight into the open chunk buffer;
* full chunks are compressed (zstd, level 1 by default), CRC'd and written
  inline, or with ``background=True`` by one thread while the caller fills the
  next chunk (zstd and ``zlib.crc32`` release the GIL; worth it only with a spare
  core), in the order they were filled, so the output bytes do not depend on
  timing;
* the file is unbuffered: every complete chunk (and its message indexes) is in
  the operating system's hands as soon as it is written, so a process killed at
  any moment leaves every chunk before the one being written readable.
"""

from __future__ import annotations

import queue
import struct
import threading
import zlib
from collections import defaultdict
from typing import BinaryIO

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from hri_tools.logs.errors import LogError

MAGIC = b"\x89MCAP0\r\n"
_MSG_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log, publish
_CHUNK_HEAD = struct.Struct("<BQQQQI")  # opcode, length, start, end, usize, crc
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_INDEX_HEAD = struct.Struct("<BQHI")  # opcode, length, channel, records byte length
COMPRESSIONS = ("zstd", "lz4", "")


def _record(record: object) -> bytes:
    rb = RecordBuilder()
    record.write(rb)  # type: ignore[attr-defined]
    return rb.end()


class _OpenChunk:
    """The chunk being filled: its records, time range and per-channel message index."""

    __slots__ = ("buf", "end", "index", "n", "start")

    def __init__(self) -> None:
        self.buf = bytearray()
        self.start = 0
        self.end = 0
        self.n = 0
        self.index: dict[int, list[int]] = {}


class ChunkedMcapWriter:
    """Write schemas, channels, messages and metadata to an MCAP stream in chunks.

    ``stream`` must be an unbuffered binary file positioned at 0. Call
    :meth:`finish` to write the summary; without it the file is a valid data
    section that ``hri doctor --recover`` reads chunk by chunk.
    """

    def __init__(self, stream: BinaryIO, *, profile: str, library: str,
                 chunk_size: int = 4 * 1024 * 1024, compression: str = "zstd",
                 compression_level: int = 1, background: bool = False) -> None:
        if compression not in COMPRESSIONS:
            raise LogError(f"unknown chunk compression {compression!r} (use zstd, lz4 or '')")
        self._stream = stream
        self._chunk_size = int(chunk_size)
        self._compression = compression
        self._level = compression_level
        self._pos = 0
        self._chunk = _OpenChunk()
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = defaultdict(int)
        self._n_messages = 0
        self._t0 = 0
        self._t1 = 0
        self._error: BaseException | None = None
        self._queue: queue.Queue[tuple | None] | None = None
        self._thread: threading.Thread | None = None
        self._compress = self._make_compressor()
        self._write_direct(MAGIC + _record(Header(profile=profile, library=library)))
        if background:
            self._queue = queue.Queue(maxsize=2)
            self._thread = threading.Thread(target=self._run, name="mcap-chunk-writer",
                                            daemon=True)
            self._thread.start()

    # -- records ---------------------------------------------------------------------

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Add a Schema record (in the open chunk); returns its id."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas[schema.id] = schema
        self._chunk.buf += _record(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str] | None = None) -> int:
        """Add a Channel record (in the open chunk); returns its id."""
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata=dict(metadata or {}))
        self._channels[channel.id] = channel
        self._chunk.buf += _record(channel)
        return channel.id

    def add_message(self, channel_id: int, log_time: int, publish_time: int,
                    parts: list[bytes | memoryview], size: int, sequence: int = 0) -> None:
        """Append a Message record whose data is the concatenation of ``parts`` (``size`` B)."""
        c = self._chunk
        if c.n == 0:
            c.start = c.end = log_time
        elif log_time < c.start:
            c.start = log_time
        elif log_time > c.end:
            c.end = log_time
        offsets = c.index.get(channel_id)
        if offsets is None:
            offsets = c.index[channel_id] = []
        offsets.append(log_time)
        offsets.append(len(c.buf))
        c.buf += _MSG_HEAD.pack(Opcode.MESSAGE, 22 + size, channel_id, sequence, log_time,
                                publish_time)
        for part in parts:
            c.buf += part
        c.n += 1
        if self._n_messages == 0:
            self._t0 = self._t1 = log_time
        else:
            self._t0 = min(self._t0, log_time)
            self._t1 = max(self._t1, log_time)
        self._n_messages += 1
        self._counts[channel_id] += 1
        if len(c.buf) >= self._chunk_size:
            self.flush_chunk()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a Metadata record (outside chunks, after the chunks already full)."""
        self._submit(("raw", _record(Metadata(name=name, metadata=dict(data))), name))

    def flush_chunk(self) -> None:
        """Close the open chunk (if it holds messages) and hand it to the writer thread."""
        c = self._chunk
        if c.n == 0:
            return
        self._chunk = _OpenChunk()
        self._submit(("chunk", c))

    # -- writing ---------------------------------------------------------------------

    def _make_compressor(self):  # type: ignore[no-untyped-def]
        if self._compression == "zstd":
            import zstandard

            # the frame's content checksum (XXH64) lets readers skip the slower CRC32
            cctx = zstandard.ZstdCompressor(level=self._level, write_checksum=True)
            return cctx.compress
        if self._compression == "lz4":
            import lz4.frame

            return lz4.frame.compress
        return bytes

    def _submit(self, item: tuple) -> None:
        if self._error is not None:
            raise LogError(f"writing the log failed: {self._error}") from self._error
        if self._queue is None:
            self._handle(item)
        else:
            self._queue.put(item)

    def _run(self) -> None:
        assert self._queue is not None
        while True:
            item = self._queue.get()
            if item is None:
                return
            if self._error is None:
                try:
                    self._handle(item)
                except BaseException as exc:  # reported to the caller on the next call
                    self._error = exc

    def _handle(self, item: tuple) -> None:
        if item[0] == "raw":
            offset = self._pos
            self._write_direct(item[1])
            self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(item[1]),
                                                        name=item[2]))
            return
        c: _OpenChunk = item[1]
        crc = zlib.crc32(c.buf)
        data = self._compress(c.buf)
        comp = self._compression.encode()
        head = _CHUNK_HEAD.pack(Opcode.CHUNK, 8 * 3 + 4 + 4 + len(comp) + 8 + len(data),
                                c.start, c.end, len(c.buf), crc)
        head += _U32.pack(len(comp)) + comp + _U64.pack(len(data))
        chunk_start = self._pos
        chunk_length = len(head) + len(data)
        index_start = chunk_start + chunk_length
        indexes = bytearray()
        offsets: dict[int, int] = {}
        for channel_id in sorted(c.index):
            pairs = c.index[channel_id]
            offsets[channel_id] = index_start + len(indexes)
            body = struct.pack(f"<{len(pairs)}Q", *pairs)
            indexes += _INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(body), channel_id,
                                        len(body))
            indexes += body
        self._write_direct(head)
        self._write_direct(data)
        self._write_direct(indexes)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=c.start, message_end_time=c.end, chunk_start_offset=chunk_start,
            chunk_length=chunk_length, message_index_offsets=offsets,
            message_index_length=len(indexes), compression=self._compression,
            compressed_size=len(data), uncompressed_size=len(c.buf)))

    def _write_direct(self, data: bytes | bytearray | memoryview) -> None:
        view = memoryview(data)
        while view.nbytes:
            n = self._stream.write(view)
            if n is None:  # non-blocking stream, not expected for files
                continue
            view = view[n:]
            self._pos += n

    def drain(self) -> None:
        """Wait until every submitted chunk and metadata record is in the file."""
        if self._thread is not None and self._queue is not None:
            self._queue.put(None)
            self._thread.join()
            self._thread = None
            self._queue = None
        if self._error is not None:
            raise LogError(f"writing the log failed: {self._error}") from self._error

    def finish(self) -> None:
        """Flush the open chunk, write DataEnd, the summary section, the footer and magic."""
        self.flush_chunk()
        self.drain()
        self._write_direct(_record(DataEnd(data_section_crc=0)))
        summary_start = self._pos
        body = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: int, records: list) -> None:
            start = body.count
            for r in records:
                r.write(body)
            if records:
                offsets.append(SummaryOffset(group_opcode=opcode,
                                             group_start=summary_start + start,
                                             group_length=body.count - start))

        stats = Statistics(
            message_count=self._n_messages, schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0,
            metadata_count=len(self._metadata_indexes), chunk_count=len(self._chunk_indexes),
            message_start_time=self._t0, message_end_time=self._t1,
            channel_message_counts=dict(self._counts))
        group(Opcode.SCHEMA, list(self._schemas.values()))
        group(Opcode.CHANNEL, list(self._channels.values()))
        group(Opcode.STATISTICS, [stats])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        offset_start = summary_start + body.count
        for so in offsets:
            so.write(body)
        summary = body.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start), crc)
        self._write_direct(summary)
        self._write_direct(_record(Footer(summary_start=summary_start,
                                          summary_offset_start=offset_start,
                                          summary_crc=crc)) + MAGIC)

    @property
    def message_count(self) -> int:
        """Messages added so far."""
        return self._n_messages

    @property
    def channels(self) -> dict[int, Channel]:
        """Channels registered so far, by id."""
        return self._channels
