"""A corpus of MCAP layouts, generated: the same messages written every way the format allows.

The messages come from an hri log (``LogWriter``); they are rewritten with the
official ``mcap.writer.Writer`` under its options (chunking, chunk size,
compression, index types, repeated schemas and channels, statistics, summary
offsets, CRCs), optionally with chosen topics split over two channels (as ``mcap
convert`` writes one channel per ROS 1 publisher), with an attachment and
metadata, and then, by byte surgery, without a summary section or with extra
padding at the end of every record (both valid MCAP). :func:`stream_counts` is the
reference: what the ``mcap`` stream reader counts per topic.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from mcap.reader import NonSeekingReader, make_reader
from mcap.writer import CompressionType, IndexType, Writer

MAGIC = b"\x89MCAP0\r\n"
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}


@dataclass(frozen=True)
class Layout:
    """One way of writing the messages (the ``mcap.writer.Writer`` options and surgery)."""

    name: str
    use_chunking: bool = True
    chunk_size: int = 8 * 1024
    compression: str = "zstd"
    index_types: IndexType = IndexType.ALL
    repeat_channels: bool = True
    repeat_schemas: bool = True
    use_statistics: bool = True
    use_summary_offsets: bool = True
    enable_crcs: bool = True
    enable_data_crcs: bool = False
    split: tuple[str, ...] = ()  # topics written on two channels, messages alternating
    summary: bool = True  # False: the summary section cut off (footer summary_start 0)
    padding: int = 0  # extra bytes at the end of every record (summary-less files only)
    extras: bool = True  # an attachment and a metadata record beside the hri metadata
    #: "start": the Statistics' message_start_time one ns late; "counts": one message of
    #: a channel counted on another (the total right); the file is otherwise valid
    wrong_statistics: str = ""


def corpus() -> list[Layout]:
    """Every combination that matters: each feature off on its own from 'all on', all off,
    for each compression; unchunked files; split channels; no summary; padding."""
    out = []
    for comp in COMPRESSIONS:
        base = f"chunked-{comp}"
        out += [
            Layout(f"{base}-all", compression=comp),
            Layout(f"{base}-no-message-index", compression=comp,
                   index_types=IndexType.ALL & ~IndexType.MESSAGE),
            Layout(f"{base}-no-chunk-index", compression=comp,
                   index_types=IndexType.ALL & ~IndexType.CHUNK),
            Layout(f"{base}-no-indexes", compression=comp, index_types=IndexType.NONE),
            Layout(f"{base}-no-statistics", compression=comp, use_statistics=False),
            Layout(f"{base}-no-repeated-channels", compression=comp, repeat_channels=False),
            Layout(f"{base}-no-repeated-schemas", compression=comp, repeat_schemas=False),
            Layout(f"{base}-no-summary-offsets", compression=comp, use_summary_offsets=False),
            Layout(f"{base}-no-crcs", compression=comp, enable_crcs=False),
            Layout(f"{base}-data-crcs", compression=comp, enable_data_crcs=True),
            Layout(f"{base}-no-attachment-metadata-index", compression=comp,
                   index_types=IndexType.CHUNK | IndexType.MESSAGE),
            Layout(f"{base}-one-big-chunk", compression=comp, chunk_size=1 << 24),
            Layout(f"{base}-split", compression=comp, split=("/joint_states", "/tf")),
            Layout(f"{base}-no-summary", compression=comp, summary=False),
            Layout(f"{base}-all-off", compression=comp, index_types=IndexType.NONE,
                   repeat_channels=False, repeat_schemas=False, use_statistics=False,
                   use_summary_offsets=False, enable_crcs=False),
        ]
    out += [
        Layout("unchunked", use_chunking=False),
        Layout("unchunked-no-statistics", use_chunking=False, use_statistics=False),
        Layout("unchunked-no-repeated", use_chunking=False, repeat_channels=False,
               repeat_schemas=False),
        Layout("unchunked-split", use_chunking=False, split=("/joint_states", "/tf")),
        Layout("unchunked-no-summary", use_chunking=False, summary=False),
        Layout("unchunked-no-summary-padded", use_chunking=False, summary=False, padding=7),
        Layout("chunked-zstd-no-summary-padded", summary=False, padding=5),
        Layout("chunked-zstd-split-no-summary", split=("/joint_states", "/tf"),
               summary=False),
        Layout("no-extras", extras=False),
        Layout("wrong-statistics-start", wrong_statistics="start"),
        Layout("wrong-statistics-counts", wrong_statistics="counts"),
        Layout("wrong-statistics-counts-lz4", compression="lz4", wrong_statistics="counts"),
    ]
    return out


def write_layout(src: Path, dst: Path, layout: Layout) -> Path:
    """Rewrite every message of the log ``src`` into ``dst`` as ``layout`` says."""
    raw = dst.with_suffix(".raw.mcap") if (not layout.summary or layout.padding) else dst
    with open(src, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        metadata = list(reader.iter_metadata())
        messages = list(reader.iter_messages(log_time_order=False))
    with open(raw, "wb") as out:
        w = Writer(out, chunk_size=layout.chunk_size,
                   compression=COMPRESSIONS[layout.compression],
                   index_types=layout.index_types, repeat_channels=layout.repeat_channels,
                   repeat_schemas=layout.repeat_schemas, use_chunking=layout.use_chunking,
                   use_statistics=layout.use_statistics,
                   use_summary_offsets=layout.use_summary_offsets,
                   enable_crcs=layout.enable_crcs, enable_data_crcs=layout.enable_data_crcs)
        w.start(profile=header.profile, library="corpus " + header.library)
        schema_ids: dict[int, int] = {}
        channel_ids: dict[tuple[int, int], int] = {}
        turn: dict[int, int] = {}
        for schema, channel, m in messages:
            if schema is not None and schema.id not in schema_ids:
                schema_ids[schema.id] = w.register_schema(schema.name, schema.encoding,
                                                          schema.data)
            k = 0
            if channel.topic in layout.split:
                k = turn.get(channel.id, 0)
                turn[channel.id] = 1 - k
            if (channel.id, k) not in channel_ids:
                channel_ids[(channel.id, k)] = w.register_channel(
                    channel.topic, channel.message_encoding,
                    schema_ids[schema.id] if schema is not None else 0,
                    {**channel.metadata, "publisher": str(k)})
            w.add_message(channel_ids[(channel.id, k)], log_time=m.log_time, data=m.data,
                          publish_time=m.publish_time, sequence=m.sequence)
        for md in metadata:
            w.add_metadata(md.name, dict(md.metadata))
        if layout.extras:
            w.add_attachment(create_time=1, log_time=2, name="calibration.yaml",
                             media_type="application/yaml", data=b"T_bd: identity\n")
            w.add_metadata("corpus", {"layout": layout.name})
        w.finish()
    if raw != dst:
        data = raw.read_bytes()
        raw.unlink()
        data = cut_summary(data)
        if layout.padding:
            data = pad_records(data, layout.padding)
        dst.write_bytes(data)
    if layout.wrong_statistics:
        dst.write_bytes(wrong_statistics(dst.read_bytes(), layout.wrong_statistics))
    return dst


def wrong_statistics(data: bytes, what: str) -> bytes:
    """The file with its Statistics record edited (``what``: see :class:`Layout`) and
    the summary CRC cleared (0: not checked)."""
    out = bytearray(data)
    pos = struct.unpack_from("<Q", data, len(data) - 8 - 20)[0]  # footer summary_start
    while out[pos] != 0x0B:  # the Statistics record of the summary
        pos += 9 + struct.unpack_from("<Q", data, pos + 1)[0]
    body = pos + 9
    if what == "start":
        (start,) = struct.unpack_from("<Q", data, body + 26)
        struct.pack_into("<Q", out, body + 26, start + 1)
    else:
        (nbytes,) = struct.unpack_from("<I", data, body + 42)
        entries = [(body + 46 + 10 * i, *struct.unpack_from("<HQ", data, body + 46 + 10 * i))
                   for i in range(nbytes // 10)]
        used = [e for e in entries if e[2] >= 2]
        a, b = used[0], next(e for e in entries if e is not used[0] and e[2] > 0)
        struct.pack_into("<HQ", out, a[0], a[1], a[2] - 1)
        struct.pack_into("<HQ", out, b[0], b[1], b[2] + 1)
    struct.pack_into("<I", out, len(data) - 8 - 4, 0)  # footer summary_crc
    return bytes(out)


def cut_summary(data: bytes) -> bytes:
    """The same file without its summary section: data section, then a Footer whose
    summary_start is 0."""
    summary_start = struct.unpack_from("<Q", data, len(data) - 8 - 20)[0]
    if summary_start == 0:
        return data
    footer = struct.pack("<BQQQI", 0x02, 20, 0, 0, 0)
    return data[:summary_start] + footer + MAGIC


def _pad(records: bytes, n: int) -> bytes:
    out = bytearray()
    pos = 0
    while pos < len(records):
        op, length = struct.unpack_from("<BQ", records, pos)
        body = records[pos + 9:pos + 9 + length]
        pos += 9 + length
        if op == 0x07:  # message indexes point at unpadded offsets: drop them
            continue
        elif op == 0x0F:  # DataEnd: the data CRC no longer holds
            body = struct.pack("<I", 0)
        if op not in (0x01, 0x02, 0x05):  # header, footer: exact size; a message's data
            body = body + b"\0" * n        # runs to the end of its record
        out += struct.pack("<BQ", op, len(body)) + body
    return bytes(out)


def pad_records(data: bytes, n: int) -> bytes:
    """``n`` extra bytes at the end of every top-level record of a summary-less file but
    messages (whose data runs to the end of the record); readers must skip them, the
    record length saying where the next record starts. (Records inside chunks stay
    unpadded: the mcap library's ``breakup_chunk``, the reference here, does not
    skip padding there.)"""
    return MAGIC + _pad(data[8:-8], n) + MAGIC


@dataclass
class Counts:
    """What the ``mcap`` stream reader counts per topic."""

    count: dict[str, int] = field(default_factory=dict)
    first: dict[str, int] = field(default_factory=dict)
    last: dict[str, int] = field(default_factory=dict)
    channels: dict[str, set[int]] = field(default_factory=dict)


def stream_counts(path: Path) -> Counts:
    """Per-topic message counts, first and last log times, channel ids, by the
    ``mcap`` library's non-seeking (stream) reader."""
    out = Counts()
    with open(path, "rb") as f:
        for _, ch, m in NonSeekingReader(f).iter_messages(log_time_order=False):
            t = ch.topic
            out.count[t] = out.count.get(t, 0) + 1
            out.first[t] = min(out.first.get(t, m.log_time), m.log_time)
            out.last[t] = max(out.last.get(t, m.log_time), m.log_time)
            out.channels.setdefault(t, set()).add(ch.id)
    return out


def attachments(path: Path) -> list[tuple[str, bytes]]:
    """(name, data) of every attachment, by the mcap stream reader."""
    from mcap.records import Attachment
    from mcap.stream_reader import StreamReader

    with open(path, "rb") as f:
        return [(r.name, r.data) for r in StreamReader(f).records if isinstance(r, Attachment)]


def names(layouts: Iterable[Layout]) -> list[str]:
    """Test ids."""
    return [lay.name for lay in layouts]
