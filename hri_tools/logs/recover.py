"""``hri doctor --recover``: rewrite a truncated or partly corrupt log into a valid one.

Every message of every chunk that decompresses with a matching CRC is copied
(bytes, times and sequence numbers unchanged) into a new, fully indexed file
written by the official ``mcap.writer.Writer``; so are every attachment and
metadata record. Chunks that are cut off or fail their CRC are dropped whole,
since which of their messages are damaged cannot be told. Schemas and channels
come from the records met in the data section and, when it is readable, from
the summary. The output is written atomically (temp name, then rename).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from mcap.records import Attachment, Channel, Metadata, Schema

from hri_tools import __version__
from hri_tools.atomic import atomic_path
from hri_tools.logs import mcap_read as mr
from hri_tools.logs.errors import LogError, LogFormatError
from hri_tools.logs.layout import Layout, read_layout
from hri_tools.logs.scan import ChunkEvent, ScanEnd, scan


@dataclass
class RecoverResult:
    """What a recovery saved and lost."""

    source: str
    output: str
    saved: int
    lost: int
    lost_exact: bool  # True when the source summary gave the true total
    chunks_ok: int
    chunks_bad: list[dict[str, Any]] = field(default_factory=list)
    orphans: int = 0  # messages whose channel record was never found
    attachments: int = 0
    metadata: int = 0
    end: str = ""
    source_complete: bool = False
    topics: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


def _summary(path: Path) -> Layout | None:
    try:
        with open(path, "rb") as f:
            return read_layout(f, path)
    except LogError:
        return None


def recover(src: str | Path, out: str | Path,
            progress: Callable[[int, int], None] | None = None) -> RecoverResult:
    """Copy every readable message of ``src`` into a valid log at ``out``."""
    src, out = Path(src), Path(out)
    if src.resolve() == out.resolve():
        raise LogError(f"{out}: --recover must write a new file, not the log itself")
    index = _summary(src)
    schemas: dict[int, Schema] = dict(index.schemas) if index else {}
    channels: dict[int, Channel] = dict(index.channels) if index else {}
    try:
        with open(src, "rb") as f:
            header = mr.read_header(f, src)
        profile, library = header.profile, header.library
    except LogFormatError:
        if not src.is_file():
            raise
        with open(src, "rb") as f:
            mr.check_magic(f, src)  # not MCAP at all: nothing to recover
        profile, library = "ros2", "unknown"
    result = RecoverResult(str(src), str(out), 0, 0, False, 0)
    bad: list[ChunkEvent] = []
    end: ScanEnd | None = None
    from mcap.writer import Writer

    with atomic_path(out, suffix=".mcap.tmp") as tmp, open(tmp, "wb") as fh:
        w = Writer(fh)
        w.start(profile=profile, library=f"{library} + hri {__version__} recover")
        schema_map: dict[int, int] = {}
        channel_map: dict[int, int] = {}
        topic_counts: dict[str, int] = {}

        def out_channel(cid: int) -> int | None:
            if cid in channel_map:
                return channel_map[cid]
            ch = channels.get(cid)
            if ch is None:
                return None
            sid = 0
            if ch.schema_id != 0:
                sc = schemas.get(ch.schema_id)
                if sc is None:
                    return None
                if sc.id not in schema_map:
                    schema_map[sc.id] = w.register_schema(sc.name, sc.encoding, sc.data)
                sid = schema_map[sc.id]
            channel_map[cid] = w.register_channel(ch.topic, ch.message_encoding, sid,
                                                  dict(ch.metadata))
            return channel_map[cid]

        def copy(m: mr.RawMessage) -> None:
            new = out_channel(m.channel_id)
            if new is None:
                result.orphans += 1
                return
            w.add_message(new, log_time=m.log_time, data=bytes(m.data),
                          publish_time=m.publish_time, sequence=m.sequence)
            topic = channels[m.channel_id].topic
            topic_counts[topic] = topic_counts.get(topic, 0) + 1
            result.saved += 1

        for event in scan(src, progress):
            if isinstance(event, Schema):
                schemas.setdefault(event.id, event)
            elif isinstance(event, Channel):
                channels.setdefault(event.id, event)
            elif isinstance(event, Metadata):
                w.add_metadata(event.name, dict(event.metadata))
                result.metadata += 1
            elif isinstance(event, Attachment):
                w.add_attachment(create_time=event.create_time, log_time=event.log_time,
                                 name=event.name, media_type=event.media_type,
                                 data=event.data)
                result.attachments += 1
            elif isinstance(event, ChunkEvent):
                if event.ok:
                    result.chunks_ok += 1
                    for m in event.messages:
                        copy(m)
                else:
                    bad.append(event)
            elif isinstance(event, mr.RawMessage):
                copy(event)
            elif isinstance(event, ScanEnd):
                end = event
        assert end is not None
        known_lost = sum(b.lost_messages or 0 for b in bad) + end.lost_at_least + result.orphans
        if index is not None and index.statistics is not None:
            result.lost = max(int(index.statistics.message_count) - result.saved, 0)
            result.lost_exact = True
        else:
            result.lost = known_lost
        result.chunks_bad = [{"offset": b.offset, "error": b.error,
                              "messages": b.lost_messages} for b in bad]
        result.end = end.reason
        result.source_complete = end.complete
        result.topics = topic_counts
        w.add_metadata("hri_recovery", {
            "source": src.name, "saved": str(result.saved), "lost": str(result.lost),
            "lost_exact": str(result.lost_exact).lower(), "end": end.reason})
        w.finish()
    with contextlib.suppress(OSError):
        out.chmod(0o644)
    return result
