"""Which way a log can be read: through its summary (indexed) or by a linear scan.

The header, footer and summary are read with the ``mcap`` library. The summary is
trusted only when it is complete and consistent (:func:`read_layout`): a summary
section with a Statistics record, every channel and schema of the data in it,
chunk indexes for every chunk of the data section (checked by walking the
data section's record headers, without reading their bodies) and no message
outside a chunk. Otherwise the log is read by a linear scan of its data
section (:mod:`linear`), which is always right and costs a pass over the file.

Every record length is checked against the file size and :data:`validate.MAX_RECORD_BYTES`
before anything is read, and reads go through :class:`BoundedFile`, so a corrupt
length field gives a one-line :class:`~hri_tools.logs.errors.LogFormatError`
rather than a huge allocation.
"""

from __future__ import annotations

import io
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
)

from hri_tools.logs.chunk_data import check_declared
from hri_tools.logs.errors import LogFormatError
from hri_tools.logs.validate import MAX_RECORD_BYTES

MAGIC = b"\x89MCAP0\r\n"
FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4
RECOVER_HINT = "run `hri doctor LOG --recover OUT` to save what can be read"
_REC = struct.Struct("<BQ")

#: what the mcap library raises on bad bytes (besides its own McapError)
LIBRARY_ERRORS: tuple[type[BaseException], ...] = (
    ValueError, struct.error, UnicodeDecodeError, KeyError, EOFError, RuntimeError,
    MemoryError, OverflowError, IndexError)


class BoundedFile:
    """A read-only view of a file whose ``read(n)`` never asks for more than what is left,
    so that a corrupt length field cannot make the reader allocate it. (Not an
    ``io.RawIOBase``: the mcap reader would wrap and later close it.)"""

    def __init__(self, f: BinaryIO, size: int) -> None:
        self._f = f
        self.size = size

    def readable(self) -> bool:
        """Always True."""
        return True

    def seekable(self) -> bool:
        """Always True."""
        return True

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        """As ``file.seek``."""
        return self._f.seek(offset, whence)

    def tell(self) -> int:
        """As ``file.tell``."""
        return self._f.tell()

    def read(self, n: int | None = -1) -> bytes:
        """At most ``n`` bytes, and never past the end of the file."""
        left = max(self.size - self._f.tell(), 0)
        return self._f.read(left if n is None or n < 0 else min(n, left))


@dataclass
class Layout:
    """What a log's header, footer and summary say, and how it will be read.

    ``indexed`` is True when the summary is complete and consistent (module doc);
    else ``reason`` says why the log is read by a linear scan. The summary fields
    are empty for a log without a summary.
    """

    path: Path
    size: int
    header: Header
    footer: Footer
    indexed: bool = False
    reason: str = ""
    has_summary: bool = False
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    statistics: Statistics | None = None
    chunk_indexes: list[ChunkIndex] = field(default_factory=list)
    metadata_indexes: list[MetadataIndex] = field(default_factory=list)
    attachment_indexes: list[AttachmentIndex] = field(default_factory=list)
    #: how the Statistics record disagrees with the chunk and message indexes ('' if not)
    statistics_disagree: str = ""
    #: offsets of the Metadata and Attachment records of the data section (indexed logs)
    metadata_offsets: list[int] = field(default_factory=list)
    attachment_offsets: list[int] = field(default_factory=list)

    @property
    def record_limit(self) -> int:
        """The largest record length this file can hold (bytes)."""
        return min(MAX_RECORD_BYTES, self.size)


def check_magic(f: BinaryIO, path: Path) -> int:
    """Check the leading magic; returns the file size."""
    size = f.seek(0, io.SEEK_END)
    f.seek(0)
    if f.read(8) != MAGIC:
        raise LogFormatError(f"{path}: not an MCAP file (bad magic)")
    return size


def record_header(f: BinaryIO, pos: int, end: int, path: Path) -> tuple[int, int]:
    """(opcode, length) of the record at ``pos``, which must end by ``end``."""
    f.seek(pos)
    head = f.read(9)
    if len(head) < 9:
        raise LogFormatError(f"{path}: truncated inside a record header at offset {pos}; "
                             f"{RECOVER_HINT}")
    opcode, length = _REC.unpack(head)
    if length > MAX_RECORD_BYTES:
        raise LogFormatError(f"{path}: record at offset {pos} claims {length} bytes, beyond "
                             f"the cap of {MAX_RECORD_BYTES} (MAX_RECORD_BYTES)")
    if pos + 9 + length > end:
        raise LogFormatError(f"{path}: record at offset {pos} claims {length} bytes, past "
                             f"the end of its section at {end}; {RECOVER_HINT}")
    return opcode, length


def read_record(f: BinaryIO, pos: int, end: int, path: Path, cls: type) -> object:
    """The record of class ``cls`` (an ``mcap.records`` class) at ``pos``."""
    from mcap.data_stream import ReadDataStream
    from mcap.exceptions import McapError

    opcode, length = record_header(f, pos, end, path)
    want = getattr(Opcode, _OPCODE_NAMES[cls])
    if opcode != want:
        raise LogFormatError(f"{path}: expected a {cls.__name__} record at offset {pos}, "
                             f"found opcode {opcode:#x}")
    body = f.read(length)
    try:
        return cls.read(ReadDataStream(io.BytesIO(body)))
    except (McapError, *LIBRARY_ERRORS) as exc:
        raise LogFormatError(f"{path}: bad {cls.__name__} record at offset {pos}: "
                             f"{exc}") from None


_OPCODE_NAMES = {Header: "HEADER", Footer: "FOOTER", Schema: "SCHEMA", Channel: "CHANNEL",
                 Statistics: "STATISTICS", ChunkIndex: "CHUNK_INDEX",
                 MetadataIndex: "METADATA_INDEX", AttachmentIndex: "ATTACHMENT_INDEX",
                 Metadata: "METADATA", Attachment: "ATTACHMENT"}


def read_header(f: BinaryIO, path: Path) -> Header:
    """The Header record right after the magic."""
    size = f.seek(0, io.SEEK_END)
    rec = read_record(f, 8, size, path, Header)
    assert isinstance(rec, Header)
    return rec


def read_footer(f: BinaryIO, path: Path, size: int) -> Footer:
    """The Footer before the trailing magic (its absence: truncated, LogFormatError)."""
    if size < 8 + 9 + FOOTER_RECORD_SIZE + 8:
        raise LogFormatError(f"{path}: truncated (no footer); {RECOVER_HINT}")
    f.seek(size - 8 - FOOTER_RECORD_SIZE)
    tail = f.read(FOOTER_RECORD_SIZE + 8)
    if tail[-8:] != MAGIC or tail[0] != Opcode.FOOTER or \
            _REC.unpack_from(tail)[1] != FOOTER_RECORD_SIZE - 9:
        raise LogFormatError(f"{path}: truncated (no footer); {RECOVER_HINT}")
    start, offset_start, crc = struct.unpack_from("<QQI", tail, 9)
    return Footer(summary_start=start, summary_offset_start=offset_start, summary_crc=crc)


def _read_summary(f: BinaryIO, layout: Layout) -> None:
    """Parse the summary section into ``layout`` (records through the library)."""
    from mcap.exceptions import McapError
    from mcap.reader import SeekingReader

    path, size, footer = layout.path, layout.size, layout.footer
    footer_pos = size - 8 - FOOTER_RECORD_SIZE
    if not 8 < footer.summary_start <= footer_pos:
        raise LogFormatError(f"{path}: footer points outside the file; {RECOVER_HINT}")
    if footer.summary_crc != 0:
        f.seek(footer.summary_start)
        crc = zlib.crc32(f.read(footer_pos - footer.summary_start))
        f.seek(footer_pos)
        crc = zlib.crc32(f.read(1 + 8 + 16), crc)
        if crc != footer.summary_crc:
            raise LogFormatError(f"{path}: summary section CRC mismatch; {RECOVER_HINT}")
    pos = footer.summary_start  # every record length checked before the library reads it
    while pos < footer_pos:
        _, length = record_header(f, pos, footer_pos, path)
        pos += 9 + length
    try:
        f.seek(0)
        summary = SeekingReader(BoundedFile(f, size),
                                record_size_limit=layout.record_limit).get_summary()
    except (McapError, *LIBRARY_ERRORS) as exc:
        raise LogFormatError(f"{path}: bad summary section ({exc}); {RECOVER_HINT}") from None
    if summary is None:
        return
    layout.has_summary = True
    layout.schemas = dict(summary.schemas)
    layout.channels = dict(summary.channels)
    layout.statistics = summary.statistics
    layout.chunk_indexes = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    layout.metadata_indexes = list(summary.metadata_indexes)
    layout.attachment_indexes = list(summary.attachment_indexes)
    for ci in layout.chunk_indexes:
        if ci.chunk_start_offset + ci.chunk_length > footer.summary_start:
            raise LogFormatError(f"{path}: chunk index points past the data section")
        check_declared(ci.uncompressed_size, ci.compression,
                       f"{path}: chunk at offset {ci.chunk_start_offset}")


def _incomplete(layout: Layout) -> str:
    """Why the summary cannot be trusted alone ('' when it can)."""
    if not layout.has_summary:
        return "no summary section"
    st = layout.statistics
    if st is None:
        return "no Statistics record in the summary"
    if st.message_count and not layout.chunk_indexes:
        return "no chunk indexes in the summary"
    if st.chunk_count != len(layout.chunk_indexes):
        return f"statistics count {st.chunk_count} chunks, the summary indexes " \
               f"{len(layout.chunk_indexes)}"
    if sum(st.channel_message_counts.values()) != st.message_count:
        return "per-channel message counts do not add up to the message count"
    used = {c for c, n in st.channel_message_counts.items() if n}
    for ci in layout.chunk_indexes:
        used.update(ci.message_index_offsets)
    missing = sorted(used - set(layout.channels))
    if missing:
        return f"channels {missing[:5]} are not in the summary"
    no_schema = sorted(ch.id for ch in layout.channels.values()
                       if ch.schema_id != 0 and ch.schema_id not in layout.schemas)
    if no_schema:
        return f"the schemas of channels {no_schema[:5]} are not in the summary"
    return ""


def _walk_data(f: BinaryIO, layout: Layout, data_start: int) -> str:
    """Walk the data section's record headers: every chunk indexed, no message outside
    a chunk; collects metadata and attachment offsets. '' when consistent."""
    end = layout.footer.summary_start
    by_offset = {ci.chunk_start_offset: ci for ci in layout.chunk_indexes}
    seen = set()
    pos = data_start
    while pos < end:
        opcode, length = record_header(f, pos, end, layout.path)
        if opcode == Opcode.MESSAGE:
            return f"messages outside chunks (first at offset {pos})"
        if opcode == Opcode.CHUNK:
            ci = by_offset.get(pos)
            if ci is None or ci.chunk_length != 9 + length:
                return f"the chunk at offset {pos} is not in the chunk index"
            if length < 40:
                raise LogFormatError(f"{layout.path}: chunk at offset {pos} is cut short")
            start, end_t, usize = struct.unpack("<QQQ", f.read(24))
            check_declared(usize, "", f"{layout.path}: chunk at offset {pos}")
            if (start, end_t, usize) != (ci.message_start_time, ci.message_end_time,
                                         ci.uncompressed_size):
                return f"the chunk at offset {pos} disagrees with its index"
            seen.add(pos)
        elif opcode == Opcode.METADATA:
            layout.metadata_offsets.append(pos)
        elif opcode == Opcode.ATTACHMENT:
            layout.attachment_offsets.append(pos)
        elif opcode == Opcode.DATA_END:
            break
        pos += 9 + length
    if seen != set(by_offset):
        return "the chunk index lists chunks that the data section does not hold"
    return ""


def _message_index_count(f: BinaryIO, pos: int, layout: Layout) -> int | None:
    """Number of entries of the MessageIndex record at ``pos`` (its channel id, u16, then
    a u32 byte length of 16-byte entries); None if there is no such record there."""
    try:
        opcode, length = record_header(f, pos, layout.footer.summary_start, layout.path)
    except LogFormatError:
        return None
    head = f.read(6)
    if opcode != Opcode.MESSAGE_INDEX or length < 6 or len(head) < 6:
        return None
    (nbytes,) = struct.unpack_from("<I", head, 2)
    return nbytes // 16


def _statistics_disagree(f: BinaryIO, layout: Layout) -> str:
    """How the Statistics record disagrees with the chunk indexes (first and last log
    times, already checked against the chunk headers by :func:`_walk_data`) and, where
    every chunk has message indexes, with their per-channel counts; '' if it agrees."""
    st = layout.statistics
    if st is None or not st.message_count or not layout.chunk_indexes:
        return ""
    cis = layout.chunk_indexes
    first = min(ci.message_start_time for ci in cis)
    last = max(ci.message_end_time for ci in cis)
    if (st.message_start_time, st.message_end_time) != (first, last):
        return f"statistics say messages from {st.message_start_time} to " \
               f"{st.message_end_time} ns, the chunk indexes from {first} to {last} ns"
    if not all(ci.message_index_offsets for ci in cis):
        return ""
    counts: dict[int, int] = {}
    for ci in cis:
        for cid, pos in ci.message_index_offsets.items():
            n = _message_index_count(f, pos, layout)
            if n is None:
                return f"the chunk index points at no MessageIndex record (offset {pos})"
            counts[cid] = counts.get(cid, 0) + n
    stated = {c: n for c, n in st.channel_message_counts.items() if n}
    found = {c: n for c, n in counts.items() if n}
    if stated != found:
        bad = sorted(c for c in set(stated) | set(found) if stated.get(c) != found.get(c))
        c = bad[0]
        return f"statistics count {stated.get(c, 0)} messages on channel {c}, its message " \
               f"indexes {found.get(c, 0)}"
    return ""


def read_layout(f: BinaryIO, path: Path) -> Layout:
    """Header, footer and summary of a log, and whether its summary can be trusted alone."""
    size = check_magic(f, path)
    header = read_header(f, path)
    footer = read_footer(f, path, size)
    layout = Layout(path=path, size=size, header=header, footer=footer)
    if footer.summary_start != 0:
        _read_summary(f, layout)
    layout.reason = _incomplete(layout)
    if not layout.reason:
        _, hlen = record_header(f, 8, size, path)
        layout.reason = _walk_data(f, layout, 8 + 9 + hlen)
    if not layout.reason:
        layout.statistics_disagree = layout.reason = _statistics_disagree(f, layout)
    layout.indexed = not layout.reason
    if not layout.indexed:
        layout.metadata_offsets.clear()
        layout.attachment_offsets.clear()
    return layout
