"""``hri info``'s per-topic bytes are the topics' message data, in every layout of
the corpus and in a bag rosbags wrote: exactly on a scan of the messages, and from
the message indexes exactly the data plus the Schema and Channel records that follow
a message in its chunk (both checked against the ``mcap`` stream reader)."""

from __future__ import annotations

from pathlib import Path

import pytest
from log_layouts import Layout, corpus, names, write_layout
from mcap.records import Channel, DataEnd, Message, Schema
from mcap.stream_reader import StreamReader

from hri_tools.logs.info import log_info
from hri_tools.logs.reader import LogReader

CORPUS = corpus()


@pytest.fixture(scope="module")
def source(tmp_path_factory, logkit):  # type: ignore[no-untyped-def]
    """An hri log of several chunks, with more messages than a 31-byte header each
    would take of its Schema and Channel records' bytes (the old sizes' excess)."""
    path = tmp_path_factory.mktemp("bytes") / "source.mcap"
    logkit.write(path, n_frames=24, chunk_size=8_000)
    return path


@pytest.fixture(scope="module")
def outdir(tmp_path_factory) -> Path:  # type: ignore[no-untyped-def]
    return tmp_path_factory.mktemp("bytes-corpus")


def _reference(path: Path) -> tuple[dict[str, int], int, int, dict[str, int]]:
    """Per topic the bytes of its messages' data; the bytes of the Schema and Channel
    records of the data section (in its chunks: what an index-based size may count as
    well); the number of messages; and per topic what the message indexes give
    exactly: its data plus each Schema or Channel record that follows one of its
    messages in a chunk (an index spans a message to the next message)."""
    channels: dict[int, str] = {}
    data: dict[str, int] = {}
    spans: dict[str, int] = {}
    other = n = 0
    last: str | None = None  # the topic of the chunk's message before, if any
    with open(path, "rb") as f:
        for rec in StreamReader(f, skip_magic=False).records:
            if isinstance(rec, DataEnd):
                break
            size = 0
            if isinstance(rec, Channel):
                channels[rec.id] = rec.topic
                size = 9 + 2 + 2 + 4 + len(rec.topic) + 4 + len(rec.message_encoding) + 4 \
                    + sum(8 + len(k) + len(v) for k, v in rec.metadata.items())
            elif isinstance(rec, Schema):
                size = 9 + 2 + 4 + len(rec.name) + 4 + len(rec.encoding) + 4 + len(rec.data)
            elif isinstance(rec, Message):
                last = channels[rec.channel_id]
                data[last] = data.get(last, 0) + len(rec.data)
                spans[last] = spans.get(last, 0) + len(rec.data)
                n += 1
                continue
            else:  # past a chunk (its message indexes, ...): no message before
                last = None
                continue
            other += size
            if last is not None:
                spans[last] += size
    return data, other, n, spans


@pytest.mark.parametrize("lay", CORPUS, ids=names(CORPUS))
def test_bytes_are_the_message_data(lay: Layout, source, outdir: Path) -> None:  # type: ignore[no-untyped-def]
    path = write_layout(source, outdir / f"bytes-{lay.name}.mcap", lay)
    want, other, n_messages, spans = _reference(path)
    got = {t.topic: t.bytes for t in log_info(path).topics}
    assert got.keys() == want.keys()
    with LogReader(path) as r:  # sizes from message indexes, or else from the messages
        indexed = r.linear is None and bool(r.index.chunk_indexes) and all(
            ci.message_index_length and ci.message_index_offsets
            for ci in r.index.chunk_indexes)
    assert got == (spans if indexed else want)
    if indexed:  # a few records in all, not a record header per message
        excess = sum(got.values()) - sum(want.values())
        assert excess <= other < 31 * n_messages, (excess, other, n_messages)


@pytest.mark.parametrize("where", ["past the chunk", "inside another record",
                                   "at a time outside the chunk"])
def test_a_message_index_off_its_chunk_is_refused(source, outdir: Path, where: str) -> None:
    """An index entry (official writer's layout) pointing past its chunk, into the
    record of the message before, or with a log time outside the chunk's: one error
    naming the file, not a wrong size or time."""
    import struct

    from mcap.reader import make_reader

    from hri_tools.logs.errors import LogFormatError

    name = where.replace(' ', '_')
    path = write_layout(source, outdir / f"badindex-{name}.mcap", Layout("all"))
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    data = bytearray(path.read_bytes())
    # a MessageIndex record (opcode 7) with two entries or more: (log time, offset) each
    ci, at = next((c, at) for c in summary.chunk_indexes
                  for at in sorted(c.message_index_offsets.values())
                  if struct.unpack_from("<I", data, at + 9 + 2)[0] >= 32)
    assert data[at] == 0x07
    first = struct.unpack_from("<Q", data, at + 15 + 8)[0]
    if where == "at a time outside the chunk":
        struct.pack_into("<Q", data, at + 15 + 16, 2**64 - 1000)  # the second's log time
    else:
        bad = ci.uncompressed_size + 100 if where == "past the chunk" else first + 1
        struct.pack_into("<Q", data, at + 15 + 16 + 8, bad)  # the second entry's offset
    path.write_bytes(bytes(data))
    with pytest.raises(LogFormatError, match=rf"{path.name}: bad message index"):
        log_info(path)


def test_bytes_of_a_bag_rosbags_wrote(tmp_path: Path) -> None:
    """A rosbag2 MCAP written by rosbags' writer (not the official ``mcap`` writer of
    the corpus): the bytes are what its message indexes give, exactly (:func:`_reference`:
    the data, and the Schema and Channel records rosbags puts after a message)."""
    from tests.logs.test_logs_convert import _write_ros2

    _write_ros2(tmp_path / "bag", "mcap")
    path = next((tmp_path / "bag").glob("*.mcap"))
    want, _, _, spans = _reference(path)
    got = {t.topic: t.bytes for t in log_info(path).topics}
    assert want and got == spans
