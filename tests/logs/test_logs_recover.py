"""doctor --recover on cut and corrupt logs, and the SIGKILL crash test."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import NonSeekingReader

from hri_tools.logs import LogFormatError, LogReader, partial_path
from hri_tools.logs.doctor import doctor
from hri_tools.logs.recover import recover

REPO = Path(__file__).resolve().parents[2]
HRI = Path(sys.executable).parent / "hri"


def readable_prefix(path: Path) -> list[tuple[str, int, bytes]]:
    """Reference: what the plain mcap stream reader yields before it hits the damage."""
    out = []
    with open(path, "rb") as f:
        try:
            for _schema, channel, m in NonSeekingReader(f, validate_crcs=True).iter_messages(
                    log_time_order=False):
                out.append((channel.topic, m.log_time, bytes(m.data)))
        except Exception:  # the cut or corrupt part
            pass
    return out


def recovered(path: Path) -> list[tuple[str, int, bytes]]:
    with LogReader(path) as r:
        return sorted((i.topic, m.log_time, bytes(m.data)) for i, m in r.messages())


@pytest.fixture(scope="module")
def chunky_log(tmp_path_factory, logkit):  # type: ignore[no-untyped-def]
    path = tmp_path_factory.mktemp("rec") / "chunky.mcap"
    logkit.write(path, n_frames=30, chunk_size=6_000)
    with LogReader(path) as r:
        assert len(r.index.chunk_indexes) >= 20
    return path


def test_recover_cut_at_half_saves_every_message_before_the_cut_chunk(chunky_log: Path,
                                                                     tmp_path: Path) -> None:
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    data = chunky_log.read_bytes()
    cut = len(data) // 2
    src = tmp_path / "cut.mcap"
    src.write_bytes(data[:cut])
    with LogReader(chunky_log) as r, open(chunky_log, "rb") as f:
        before = [ci for ci in r.index.chunk_indexes
                  if ci.chunk_start_offset + ci.chunk_length <= cut]
        chunks = [rec for rec in StreamReader(f, emit_chunks=True).records
                  if isinstance(rec, Chunk)][:len(before)]
        want = sorted((r.topics_by_id[m.channel_id].topic, m.log_time, bytes(m.data))
                      for chunk in chunks for m in breakup_chunk(chunk)
                      if isinstance(m, Message))
        total = r.message_count
    out = tmp_path / "fixed.mcap"
    res = recover(src, out)
    assert res.chunks_ok == len(before) and res.saved == len(want) < total
    assert not res.lost_exact
    # every message of every chunk before the cut's chunk, and nothing else
    assert recovered(out) == want
    assert sorted(readable_prefix(src)) == want  # the mcap stream reader agrees
    with LogReader(out) as r:  # the rewrite is a valid, fully indexed log
        assert r.metadata["hri_recovery"]["saved"] == str(res.saved)
        assert r.hri_metadata["source"] == "test"
        assert len(list(r.frames())) > 0
    assert not doctor(out).failed


@pytest.mark.parametrize("where", ["header", "0.3", "0.5", "0.9", "summary", "footer"])
def test_truncated_logs(chunky_log: Path, tmp_path: Path, where: str) -> None:
    data = chunky_log.read_bytes()
    with LogReader(chunky_log) as r:
        summary_start = r.index.footer.summary_start
        total = r.message_count
    cut = {"header": 12, "summary": summary_start + 20, "footer": len(data) - 5}.get(
        where) or int(len(data) * float(where))
    src = tmp_path / "cut.mcap"
    src.write_bytes(data[:cut])
    with pytest.raises(LogFormatError, match=r"truncated|cut|summary"):
        LogReader(src)
    report = doctor(src)
    assert report.failed
    assert {c.name for c in report.checks if c.status == "failed"} >= {"summary"}
    out = tmp_path / "out.mcap"
    res = recover(src, out)
    assert recovered(out) == sorted(readable_prefix(src))
    if where in ("summary", "footer"):
        assert res.saved == total and res.source_complete
    elif where == "header":
        assert res.saved == 0
    else:
        assert 0 < res.saved < total


@pytest.mark.parametrize("compression", ["", "zstd"])
def test_bad_crc_chunk(tmp_path: Path, logkit, compression: str) -> None:  # type: ignore[no-untyped-def]
    good = tmp_path / "good.mcap"
    logkit.write(good, n_frames=12, chunk_size=6_000, compression=compression)
    with LogReader(good) as r:
        ci = r.index.chunk_indexes[5]
        total = r.message_count
    data = bytearray(good.read_bytes())
    pos = ci.chunk_start_offset + ci.chunk_length - 100  # inside the chunk's records
    data[pos] ^= 0xFF
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with LogReader(bad) as r, pytest.raises(LogFormatError,
                                            match=r"CRC mismatch|cannot decompress"):
        list(r.messages())
    report = doctor(bad)
    crc = next(c for c in report.checks if c.name == "chunk CRCs")
    assert crc.status == "failed" and f"offset {ci.chunk_start_offset}" in crc.detail
    res = recover(bad, tmp_path / "out.mcap")
    assert res.lost_exact and res.saved + res.lost == total and res.lost > 0
    assert res.chunks_bad[0]["offset"] == ci.chunk_start_offset
    assert res.chunks_bad[0]["messages"] == res.lost  # counted from its message index


_RECORDER = textwrap.dedent("""
    import sys, numpy as np
    from hri_tools.logs import LogWriter
    with LogWriter(sys.argv[1], {"source": "crash-test"}, chunk_size=60_000) as w:
        i = 0
        while True:
            w.write_depth(i * 33_000_000, np.full((60, 80), i % 60000, np.uint16))
            for k in range(3):
                t = i * 33_000_000 + k * 11_000_000
                w.write_joint_state(t, ["a", "b"], [(i % 1000) * 1e-3, k])
            i += 1
            if i == 150:
                print("ready", flush=True)
""")


def test_sigkill_mid_write_then_recover(tmp_path: Path) -> None:
    out = tmp_path / "rec.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _RECORDER, str(out)], cwd=REPO,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
    time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=20)
    partial = partial_path(out)
    assert not out.exists() and partial.exists()
    ref = readable_prefix(partial)
    assert len(ref) > 400
    fixed = tmp_path / "fixed.mcap"
    cli = subprocess.run([str(HRI), "doctor", str(partial), "--recover", str(fixed), "--json"],
                         capture_output=True, text=True, cwd=REPO, timeout=60)
    assert cli.returncode == 1, cli.stderr  # the partial file fails its checks...
    assert "Traceback" not in cli.stderr and "checks failed" in cli.stderr
    assert recovered(fixed) == sorted(ref)  # ...and keeps every message of complete chunks
    with LogReader(fixed) as r:
        frames = list(r.frames(require_camera_info=False))
        values = [int(f.depth_mm[0, 0]) for f in frames]
        assert values == list(range(len(values)))  # nothing skipped before the last chunk
        assert r.hri_metadata["source"] == "crash-test"
        assert sum(f.matched for f in frames) >= len(frames) - 1
    assert np.all(np.diff(values) == 1)
