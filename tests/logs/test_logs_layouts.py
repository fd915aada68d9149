"""Every MCAP layout reads alike: the generated corpus (log_layouts) against the mcap stream
reader and against the same messages read from the original hri log.

For every file: ``hri info`` per-topic counts and first/last log times equal what the
``mcap`` stream reader counts; frames, joint states, transforms and camera models
equal the original's; ``hri doctor`` passes; the summary is used exactly when it is
complete.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from log_layouts import Layout, attachments, corpus, names, stream_counts, write_layout
from mcap.writer import IndexType

from hri_tools.logs import LogReader, LogWriter
from hri_tools.logs.doctor import doctor
from hri_tools.logs.info import log_info
from hri_tools.logs.recover import recover

CORPUS = corpus()


@pytest.fixture(scope="module")
def source(tmp_path_factory, logkit):  # type: ignore[no-untyped-def]
    """An hri log (several chunks) and what LogReader reads from it."""
    path = tmp_path_factory.mktemp("layouts") / "source.mcap"
    logkit.write(path, n_frames=8, chunk_size=8_000)
    return path, _read_all(path)


@pytest.fixture(scope="module")
def outdir(tmp_path_factory) -> Path:  # type: ignore[no-untyped-def]
    return tmp_path_factory.mktemp("corpus")


def _read_all(path: Path) -> dict:
    with LogReader(path) as r:
        frames = [(f.stamp_ns, f.log_time_ns, f.depth_mm.copy(), f.matched,
                   None if f.joints is None or f.joints.position is None
                   else f.joints.position.copy()) for f in r.frames()]
        traj = r.joint_states()
        return {"frames": frames, "stamps": traj.stamps_ns, "q": traj.position,
                "qd": traj.velocity, "names": traj.names, "tf_static": r.tf_static(),
                "tf": [[(t.parent, t.child, t.T) for t in m] for m in r.tf()],
                "camera": r.image_camera().camera, "last": r.last_stamp(),
                "poses": r.poses().poses, "meta": r.hri_metadata}


def _expect_indexed(lay: Layout) -> bool:
    return lay.summary and lay.use_chunking and bool(lay.index_types & IndexType.CHUNK) \
        and lay.use_statistics and lay.repeat_channels and lay.repeat_schemas \
        and not lay.wrong_statistics


def _check_same(got: dict, want: dict) -> None:
    assert len(got["frames"]) == len(want["frames"]) > 0
    for a, b in zip(got["frames"], want["frames"], strict=True):
        assert a[:2] == b[:2] and a[3] == b[3]
        np.testing.assert_array_equal(a[2], b[2])
        if b[4] is not None:
            np.testing.assert_array_equal(a[4], b[4])
    np.testing.assert_array_equal(got["stamps"], want["stamps"])
    np.testing.assert_array_equal(got["q"], want["q"])
    np.testing.assert_array_equal(got["qd"], want["qd"])
    assert got["names"] == want["names"] and got["camera"] == want["camera"]
    assert got["last"] == want["last"] and got["meta"] == want["meta"]
    assert got["tf_static"].keys() == want["tf_static"].keys()
    for k, T in want["tf_static"].items():
        np.testing.assert_array_equal(got["tf_static"][k], T)
    assert len(got["tf"]) == len(want["tf"])
    for a, b in zip(got["tf"], want["tf"], strict=True):
        assert [x[:2] for x in a] == [x[:2] for x in b]
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x[2], y[2])
    np.testing.assert_array_equal(got["poses"], want["poses"])


def _check_info(path: Path) -> None:
    ref = stream_counts(path)
    info = log_info(path)
    got = {t.topic: t for t in info.topics}
    assert set(got) == set(ref.count)
    for topic, n in ref.count.items():
        t = got[topic]
        assert (t.count, t.first_ns, t.last_ns) == (n, ref.first[topic], ref.last[topic]), topic
        assert t.channels == len(ref.channels[topic])
    assert info.message_count == sum(ref.count.values())
    assert info.start_ns == min(ref.first.values()) and info.end_ns == max(ref.last.values())


@pytest.mark.parametrize("lay", CORPUS, ids=names(CORPUS))
def test_layout_reads_like_the_original(lay: Layout, source, outdir: Path) -> None:  # type: ignore[no-untyped-def]
    src, want = source
    path = write_layout(src, outdir / f"{lay.name}.mcap", lay)
    _check_info(path)
    ref = stream_counts(path)
    with LogReader(path) as r:
        assert r.compiled == _expect_indexed(lay), r.index.reason
        assert {t: i.count for t, i in r.topics.items()} == ref.count
        assert (r.start_ns, r.end_ns) == (min(ref.first.values()), max(ref.last.values()))
        for topic in lay.split:
            assert len(r.topics[topic].channel_ids) == 2
            assert sum(r.topics[topic].channel_counts) == r.topics[topic].count
        if lay.extras:
            assert r.metadata["corpus"] == {"layout": lay.name}
    _check_same(_read_all(path), want)
    report = doctor(path)
    assert not report.failed, [c for c in report.checks if c.status == "failed"]
    summary = next(c for c in report.checks if c.name == "summary")
    assert (summary.status == "warned") == bool(lay.wrong_statistics), summary
    if lay.wrong_statistics:
        assert "statistics" in r.index.reason and "statistics" in summary.detail


@pytest.mark.parametrize("compression", ["zstd", "lz4", ""])
@pytest.mark.parametrize("chunk_size", [4_000, 1 << 22])
def test_our_writer_layouts(tmp_path: Path, logkit, compression: str, chunk_size: int,
                            source) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "ours.mcap"
    logkit.write(path, n_frames=8, chunk_size=chunk_size, compression=compression)
    _check_info(path)
    with LogReader(path) as r:
        assert r.compiled
    _check_same(_read_all(path), source[1])
    assert not doctor(path).failed


def test_recover_keeps_attachments_and_metadata(source, outdir: Path) -> None:  # type: ignore[no-untyped-def]
    src, want = source
    lay = Layout("recover-me", summary=False, split=("/joint_states",))
    path = write_layout(src, outdir / "recover-me.mcap", lay)
    out = outdir / "recovered.mcap"
    res = recover(path, out)
    assert res.attachments == 1 and attachments(out) == attachments(path) != []
    with LogReader(out) as r:
        assert r.compiled and r.metadata["corpus"] == {"layout": "recover-me"}
        assert r.hri_metadata == want["meta"]
        assert len(r.topics["/joint_states"].channel_ids) == 2
    _check_same(_read_all(out), want)


def test_info_json_shows_channels(source, outdir: Path) -> None:  # type: ignore[no-untyped-def]
    from click.testing import CliRunner

    from cli.logs import info

    lay = Layout("cli-split", use_chunking=False, summary=False,
                 split=("/joint_states", "/tf"))
    path = write_layout(source[0], outdir / "cli-split.mcap", lay)
    res = CliRunner().invoke(info, [str(path), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    topics = {t["topic"]: t for t in data["topics"]}
    ref = stream_counts(path)
    assert topics["/joint_states"]["channels"] == 2 and topics["/tf"]["channels"] == 2
    assert topics["/joint_states"]["count"] == ref.count["/joint_states"]
    assert data["layout"].startswith("linear scan (no summary section")
    res = CliRunner().invoke(info, [str(path)])
    assert res.exit_code == 0 and "linear scan" in res.output


@pytest.mark.parametrize("encoding", ["ros1", "cdr"])
def test_ros1_profile_is_refused_by_every_reader_and_doctor(tmp_path: Path,
                                                            encoding: str) -> None:
    """A file the rest of hri cannot read (ROS 1 serialisation) fails doctor."""
    from mcap.writer import Writer

    from hri_tools.logs import LogTopicError

    path = tmp_path / "ros1.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros1", library="test")
        sid = w.register_schema("sensor_msgs/JointState", "ros1msg", b"string[] name")
        cid = w.register_channel("/joint_states", encoding, sid)
        w.add_message(cid, log_time=1, data=b"\0" * 8, publish_time=1)
        w.finish()
    with LogReader(path) as r, pytest.raises(LogTopicError, match="'ros1'"):
        r.joint_states()
    report = doctor(path)
    check = next(c for c in report.checks if c.name == "message encoding")
    assert check.status == "failed" and "ros1" in check.detail and report.failed


def test_writer_roundtrip_is_the_same_bytes(source, outdir: Path) -> None:  # type: ignore[no-untyped-def]
    """The corpus rewrites messages, never changes them (guards the corpus itself)."""
    from mcap.reader import make_reader

    src, _ = source
    path = write_layout(src, outdir / "bytes.mcap", Layout("bytes", split=("/tf",)))
    with open(src, "rb") as a, open(path, "rb") as b:
        ma = sorted((c.topic, m.log_time, m.data) for _, c, m in make_reader(a).iter_messages())
        mb = sorted((c.topic, m.log_time, m.data) for _, c, m in make_reader(b).iter_messages())
    assert ma == mb


def test_logwriter_is_indexed(tmp_path: Path) -> None:
    path = tmp_path / "w.mcap"
    with LogWriter(path) as w:
        w.write_joint_state(0, ["a"], [0.0])
    with LogReader(path) as r:
        assert r.compiled and r.index.reason == ""


def test_a_message_outside_the_chunks_is_not_missed(source, outdir: Path) -> None:  # type: ignore[no-untyped-def]
    """A complete-looking summary, but one more message at the top level of the data
    section (valid MCAP): the walk of the data section sees it and reads linearly."""
    import struct

    src, _ = source
    path = write_layout(src, outdir / "outside.mcap",
                        Layout("outside", use_summary_offsets=False, enable_crcs=False))
    data = path.read_bytes()
    summary_start = struct.unpack_from("<Q", data, len(data) - 8 - 20)[0]
    data_end = summary_start - 9 - 4  # DataEnd: opcode, length, crc
    assert data[data_end] == 0x0F
    with LogReader(path) as r:
        cid = r.topics["/joint_states"].channel_ids[0]
        last = r.end_ns
        m = list(r.messages(["/joint_states"]))[-1][1]
        body = struct.pack("<HIQQ", cid, 99, last + 1, last + 1) + bytes(m.data)
    record = struct.pack("<BQ", 0x05, len(body)) + body
    patched = bytearray(data[:data_end] + record + data[data_end:])
    struct.pack_into("<Q", patched, len(patched) - 8 - 20, summary_start + len(record))
    path.write_bytes(bytes(patched))
    with LogReader(path) as r:
        assert not r.compiled and "outside chunks" in r.index.reason
        assert r.topics["/joint_states"].count == stream_counts(path).count["/joint_states"]
        assert r.end_ns == last + 1
    _check_info(path)
    report = doctor(path)
    counts = next(c for c in report.checks if c.name == "message counts")
    assert counts.status == "failed"  # statistics that miss a message: not valid MCAP


def test_one_topic_with_two_types_is_refused_everywhere(tmp_path: Path) -> None:
    from mcap.writer import Writer

    from hri_tools.logs import LogTopicError

    path = tmp_path / "mixed.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        a = w.register_schema("sensor_msgs/msg/JointState", "ros2msg", b"string[] name")
        b = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        ca = w.register_channel("/joint_states", "cdr", a)
        cb = w.register_channel("/joint_states", "cdr", b)
        w.add_message(ca, log_time=1, data=b"\0\1\0\0" + b"\0" * 16, publish_time=1)
        w.add_message(cb, log_time=2, data=b"\0\1\0\0\1\0\0\0\0\0\0\0", publish_time=2)
        w.finish()
    with LogReader(path) as r:
        info = r.topics["/joint_states"]
        assert info.channel_ids == (ca, cb) and info.count == 2 and info.conflict
        with pytest.raises(LogTopicError, match="differ in type"):
            r.joint_states()
    check = next(c for c in doctor(path).checks if c.name == "message encoding")
    assert check.status == "failed" and "/joint_states" in check.detail
