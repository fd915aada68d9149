"""Walk an MCAP file record by record from the start, surviving truncation and corruption.

Used by ``hri doctor`` (checks) and ``--recover`` (rewrite). The scan never
trusts the summary: it reads the data section in order, decodes every chunk
(CRC checked), and reports each event as it goes, so memory stays at one chunk.
It stops at the DataEnd record, at the end of the file, or at the first record
whose header or length cannot be right (a length past the end of the file is
never read). Reading a damaged file is beyond the ``mcap`` library, so the
records are walked here; each is parsed with the library's record classes.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Metadata, Schema

from hri_tools.logs import mcap_read as mr
from hri_tools.logs.errors import LogError, LogFormatError
from hri_tools.logs.validate import MAX_CHUNK_BYTES

_KNOWN_OPCODES = {int(o) for o in Opcode}
_SUMMARY_OPCODES = {Opcode.CHUNK_INDEX, Opcode.STATISTICS, Opcode.SUMMARY_OFFSET,
                    Opcode.ATTACHMENT_INDEX, Opcode.METADATA_INDEX, Opcode.FOOTER}


@dataclass
class ChunkEvent:
    """One chunk met by the scan; ``messages`` is empty unless ``ok``.

    ``lost_messages`` (from the MessageIndex records after a bad chunk) is final
    only once the scan has ended.
    """

    offset: int
    length: int
    ok: bool
    error: str = ""
    messages: list[mr.RawMessage] = field(default_factory=list)
    lost_messages: int | None = None  # known count of messages in a bad chunk


@dataclass
class ScanEnd:
    """How the scan ended."""

    size: int
    offset: int
    complete: bool  # reached DataEnd/summary: the data section is whole
    reason: str
    lost_at_least: int = 0  # messages counted in a cut-off last chunk


Event = Schema | Channel | Metadata | Attachment | ChunkEvent | mr.RawMessage | ScanEnd


def _partial_count(body: memoryview) -> int:
    """Messages whose records survive in the readable prefix of a cut-off zstd chunk."""
    try:
        (n,) = struct.unpack_from("<I", body, 28)
        if bytes(body[32:32 + n]) != b"zstd":
            return 0
        import zstandard

        data = bytes(body[40 + n:])
        dobj = zstandard.ZstdDecompressor().decompressobj()
        parts, size = [], 0
        for k in range(0, len(data), 1024):  # small steps: the output stays capped
            parts.append(dobj.decompress(data[k:k + 1024]))
            size += len(parts[-1])
            if size > MAX_CHUNK_BYTES:
                return 0
        out = b"".join(parts)
    except Exception:
        return 0
    count, pos, view = 0, 0, memoryview(out)
    while pos + 9 <= view.nbytes:
        opcode, length = struct.unpack_from("<BQ", view, pos)
        if pos + 9 + length > view.nbytes:
            break
        count += opcode == Opcode.MESSAGE
        pos += 9 + length
    return count


def scan(path: str | Path, progress: Callable[[int, int], None] | None = None
         ) -> Iterator[Event]:
    """Yield the records of the data section in file order, then a :class:`ScanEnd`.

    Chunk contents come as the chunk's Schema/Channel records, then a
    :class:`ChunkEvent` carrying its messages. ``progress(done_bytes, total)`` is
    called after each record.
    """
    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such log file")
    decoder = mr.ChunkDecoder(path, validate_crcs=True)
    with open(path, "rb") as f:
        size = mr.check_magic(f, path)
        pos = 8
        f.seek(pos)
        last_bad: ChunkEvent | None = None
        while True:
            if progress is not None:
                progress(pos, size)
            head = f.read(9)
            if len(head) == 0:
                yield ScanEnd(size, pos, False, f"file ends at offset {pos} without a "
                                                "summary (cut or killed while writing)")
                return
            if len(head) < 9:
                yield ScanEnd(size, pos, False, f"file cut inside a record header at {pos}")
                return
            opcode, length = struct.unpack("<BQ", head)
            if opcode not in _KNOWN_OPCODES and opcode < 0x80:
                yield ScanEnd(size, pos, False, f"corrupt record header at offset {pos} "
                                                f"(opcode {opcode:#x})")
                return
            if pos + 9 + length > size:
                name = Opcode(opcode).name.lower() if opcode in _KNOWN_OPCODES else "record"
                lost = 0
                if opcode == Opcode.CHUNK:
                    lost = _partial_count(memoryview(f.read(size - pos - 9)))
                yield ScanEnd(size, pos, False, f"file cut inside a {name} record at offset "
                                                f"{pos} ({size - pos} of {9 + length} bytes)",
                              lost)
                return
            body = f.read(length)
            if opcode == Opcode.DATA_END or opcode in _SUMMARY_OPCODES:
                yield ScanEnd(size, pos, True, "data section complete")
                return
            if opcode == Opcode.CHUNK:
                inner, event = _decode_chunk(decoder, path, body, pos, 9 + length)
                yield from inner
                yield event
                last_bad = None if event.ok else event
            elif opcode == Opcode.MESSAGE_INDEX and last_bad is not None:
                (n,) = struct.unpack_from("<I", body, 2)
                last_bad.lost_messages = (last_bad.lost_messages or 0) + n // 16
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA, Opcode.ATTACHMENT):
                try:
                    record = mr.parse_record(opcode, body, path)
                except LogFormatError:
                    record = None
                if record is not None:
                    yield record
            elif opcode == Opcode.MESSAGE and length >= 22:
                ch, seq, lt, pt = struct.unpack_from("<HIQQ", body, 0)
                yield mr.RawMessage(ch, seq, lt, pt, memoryview(body)[22:])
            pos += 9 + length


def _decode_chunk(decoder: mr.ChunkDecoder, path: Path, body: bytes, offset: int,
                  length: int) -> tuple[list[Event], ChunkEvent]:
    """The Schema/Channel records of one chunk record, and its :class:`ChunkEvent`."""
    inner: list[Event] = []
    messages: list[mr.RawMessage] = []
    try:
        records = decoder.decode(memoryview(body), offset)
        for op, rec in mr.iter_records(records, path, offset):
            if op == Opcode.MESSAGE:
                if rec.nbytes < 22:
                    raise LogFormatError(f"{path}: chunk at offset {offset}: message cut short")
                ch, seq, lt, pt = struct.unpack_from("<HIQQ", rec, 0)
                messages.append(mr.RawMessage(ch, seq, lt, pt, rec[22:]))
            elif op in (Opcode.SCHEMA, Opcode.CHANNEL):
                inner.append(mr.parse_record(op, rec, path))
    except LogFormatError as exc:
        return [], ChunkEvent(offset, length, False, str(exc).split(": ", 1)[-1])
    return inner, ChunkEvent(offset, length, True, messages=messages)
