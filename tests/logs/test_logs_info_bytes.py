"""``hri info``'s per-topic bytes are the topics' message data, in every layout of
the corpus: exactly on a linear scan, and from the message indexes within the
Schema and Channel records a chunk holds (checked against the ``mcap`` stream
reader)."""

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
    """An hri log of several chunks."""
    path = tmp_path_factory.mktemp("bytes") / "source.mcap"
    logkit.write(path, n_frames=4, chunk_size=8_000)
    return path


@pytest.fixture(scope="module")
def outdir(tmp_path_factory) -> Path:  # type: ignore[no-untyped-def]
    return tmp_path_factory.mktemp("bytes-corpus")


def _reference(path: Path) -> tuple[dict[str, int], int, int]:
    """Per topic the bytes of its messages' data; the bytes of the Schema and Channel
    records of the data section (in its chunks: what an index-based size may count as
    well); the number of messages."""
    channels: dict[int, str] = {}
    data: dict[str, int] = {}
    other = n = 0
    with open(path, "rb") as f:
        for rec in StreamReader(f, skip_magic=False).records:
            if isinstance(rec, DataEnd):
                break
            if isinstance(rec, Channel):
                channels[rec.id] = rec.topic
                other += 9 + 2 + 2 + 4 + len(rec.topic) + 4 + len(rec.message_encoding) + 4 \
                    + sum(8 + len(k) + len(v) for k, v in rec.metadata.items())
            elif isinstance(rec, Schema):
                other += 9 + 2 + 4 + len(rec.name) + 4 + len(rec.encoding) + 4 + len(rec.data)
            elif isinstance(rec, Message):
                topic = channels[rec.channel_id]
                data[topic] = data.get(topic, 0) + len(rec.data)
                n += 1
    return data, other, n


@pytest.mark.parametrize("lay", CORPUS, ids=names(CORPUS))
def test_bytes_are_the_message_data(lay: Layout, source, outdir: Path) -> None:  # type: ignore[no-untyped-def]
    path = write_layout(source, outdir / f"bytes-{lay.name}.mcap", lay)
    want, other, n = _reference(path)
    got = {t.topic: t.bytes for t in log_info(path).topics}
    assert got.keys() == want.keys()
    with LogReader(path) as r:
        linear = r.linear is not None
    for topic, n in want.items():
        if linear:
            assert got[topic] == n, topic
        else:
            assert n <= got[topic] <= n + other, topic
    if not linear:  # a few records in all, not a record header per message
        assert sum(got.values()) - sum(want.values()) <= other < 31 * n


@pytest.mark.parametrize("where", ["past the chunk", "inside another record"])
def test_a_message_index_off_its_chunk_is_refused(source, outdir: Path, where: str) -> None:
    """An index entry (official writer's layout) pointing past its chunk, or into the
    record of the message before: one error naming the file, not a wrong size."""
    import struct

    from mcap.reader import make_reader

    from hri_tools.logs.errors import LogFormatError

    path = write_layout(source, outdir / f"badindex-{where[:4]}.mcap", Layout("all"))
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    data = bytearray(path.read_bytes())
    # a MessageIndex record (opcode 7) with two entries or more: (log time, offset) each
    ci, at = next((c, at) for c in summary.chunk_indexes
                  for at in sorted(c.message_index_offsets.values())
                  if struct.unpack_from("<I", data, at + 9 + 2)[0] >= 32)
    assert data[at] == 0x07
    first = struct.unpack_from("<Q", data, at + 15 + 8)[0]
    bad = ci.uncompressed_size + 100 if where == "past the chunk" else first + 1
    struct.pack_into("<Q", data, at + 15 + 16 + 8, bad)  # the second entry's offset
    path.write_bytes(bytes(data))
    with pytest.raises(LogFormatError, match=rf"{path.name}: bad message index"):
        log_info(path)
