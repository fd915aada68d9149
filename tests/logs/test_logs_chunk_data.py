"""Chunks are decompressed within their declared size (logs/chunk_data.py): an lz4 or
zstd chunk that expands beyond it is refused before it is held in memory.

Files are written by the official mcap writer, then a chunk's frame is replaced by one
built with the lz4 library (byte surgery)."""

from __future__ import annotations

import struct
import sys
from pathlib import Path

import lz4.frame
import pytest
import zstandard
from mcap.writer import CompressionType, Writer

from hri_tools.logs import LogFormatError, LogReader
from hri_tools.logs.chunk_data import decompress

MAGIC = b"\x89MCAP0\r\n"


def _lz4_bomb(path: Path, expand_mib: int) -> Path:
    """An unsummarised log whose one lz4 chunk declares its true records' size but
    whose frame goes on with ``expand_mib`` MiB of zeros."""
    base = path.with_suffix(".base.mcap")
    with open(base, "wb") as f:
        w = Writer(f, compression=CompressionType.LZ4, enable_crcs=False)
        w.start(profile="ros2", library="t")
        s = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        c = w.register_channel("/a", "cdr", s)
        w.add_message(c, log_time=1, data=b"x" * 10, publish_time=1)
        w.finish()
    src = base.read_bytes()
    (hlen,) = struct.unpack_from("<Q", src, 9)
    pos = 8 + 9 + hlen
    op, ln = struct.unpack_from("<BQ", src, pos)
    assert op == 6  # the chunk
    body = src[pos + 9:pos + 9 + ln]
    st, en, usize, _ = struct.unpack_from("<QQQI", body, 0)
    (n,) = struct.unpack_from("<I", body, 28)
    (clen,) = struct.unpack_from("<Q", body, 32 + n)
    recs = lz4.frame.decompress(body[40 + n:40 + n + clen])
    cctx = lz4.frame.LZ4FrameCompressor()
    parts = [cctx.begin(), cctx.compress(recs)]
    zeros = b"\0" * (1 << 20)
    parts += [cctx.compress(zeros) for _ in range(expand_mib)]
    parts.append(cctx.flush())
    bomb = b"".join(parts)
    nb = (struct.pack("<QQQI", st, en, usize, 0) + struct.pack("<I", n) + body[32:32 + n]
          + struct.pack("<Q", len(bomb)) + bomb)
    out = (MAGIC + src[8:pos] + struct.pack("<BQ", 6, len(nb)) + nb
           + struct.pack("<BQI", 0x0F, 4, 0) + struct.pack("<BQQQI", 2, 20, 0, 0, 0) + MAGIC)
    path.write_bytes(out)
    return path


def test_lz4_output_stops_at_the_declared_size() -> None:
    frame = lz4.frame.compress(b"\0" * (64 << 20))
    with pytest.raises(LogFormatError, match="declared 100 bytes"):
        decompress(frame, "lz4", 100, "f: chunk at offset 8")
    assert bytes(decompress(lz4.frame.compress(b"abc"), "lz4", 3, "f")) == b"abc"
    with pytest.raises(LogFormatError, match="size mismatch"):
        decompress(lz4.frame.compress(b"abc"), "lz4", 4, "f")


def test_zstd_output_stops_at_the_declared_size() -> None:
    frame = zstandard.ZstdCompressor(write_content_size=False).compress(b"\0" * (64 << 20))
    with pytest.raises(LogFormatError, match="f: "):
        decompress(frame, "zstd", 100, "f")
    frame = zstandard.ZstdCompressor().compress(b"\0" * 1000)
    with pytest.raises(LogFormatError, match="zstd frame of 1000 bytes, declared 100"):
        decompress(frame, "zstd", 100, "f")


def test_lz4_bomb_is_refused_by_the_linear_reader(tmp_path: Path) -> None:
    p = _lz4_bomb(tmp_path / "bomb.mcap", 64)
    with pytest.raises(LogFormatError, match="lz4 frame does not end"), LogReader(p) as r:
        list(r.messages())


def test_lz4_bomb_stays_within_a_memory_limit(tmp_path: Path) -> None:
    """`hri info` and `hri doctor` on a small file whose lz4 chunk expands to 1.2 GiB,
    under a 1 GiB address-space limit: refused in one line, no MemoryError."""
    import resource
    import subprocess

    hri_bin = Path(sys.executable).with_name("hri")

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    p = _lz4_bomb(tmp_path / "bomb.mcap", 1200)
    assert p.stat().st_size < 10 << 20
    for cmd in ("info", "doctor"):
        proc = subprocess.run([str(hri_bin), cmd, str(p)], capture_output=True, text=True,
                              timeout=120, preexec_fn=limit)
        lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
        assert proc.returncode in (1, 2) and len(lines) == 1, proc.stderr
        assert str(p) in lines[0] and "MemoryError" not in proc.stderr


def test_indexed_lz4_chunks_are_checked_bounded_before_the_library_reads_them(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """On the indexed path the library decompresses lz4 without a limit: every lz4
    chunk goes through the bounded decoder first, once per reader."""
    from hri_tools.logs import mcap_read

    p = tmp_path / "lz4.mcap"
    with open(p, "wb") as f:
        w = Writer(f, compression=CompressionType.LZ4, chunk_size=200)
        w.start(profile="ros2", library="t")
        s = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        c = w.register_channel("/a", "cdr", s)
        for k in range(20):
            w.add_message(c, log_time=k, data=bytes([k]) * 64, publish_time=k)
        w.finish()
    seen: list[int] = []
    real = mcap_read.read_chunk

    def counting(f, ci, decoder):  # type: ignore[no-untyped-def]
        seen.append(ci.chunk_start_offset)
        return real(f, ci, decoder)

    monkeypatch.setattr(mcap_read, "read_chunk", counting)
    with LogReader(p) as r:
        assert r.linear is None  # the indexed (library) path
        n_chunks = len(r.index.chunk_indexes)
        assert n_chunks > 1
        assert len(list(r.messages())) == 20
        assert sorted(seen) == sorted(ci.chunk_start_offset for ci in r.index.chunk_indexes)
        list(r.messages())
        assert len(seen) == n_chunks  # once per reader
