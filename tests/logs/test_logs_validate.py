"""Values read from a log are checked at the boundary (logs/validate.py): every reader
refuses what doctor fails, with exit 2 and one line naming the file, topic and field.

Bad logs are a fixture rewritten by the official mcap writer with one topic's messages
changed through rosbags' deserializer/serializer (not our encoders); corrupt files are
byte surgery."""

from __future__ import annotations

import math
import random
import struct
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from cli import common
from cli.main import hri
from hri_tools.logs import LogFormatError, LogReader
from hri_tools.logs import validate as val
from hri_tools.logs.doctor import doctor
from hri_tools.logs.errors import LogValueError

FIXTURE = Path(__file__).resolve().parents[2] / "fixtures" / "static_obstacles.mcap"
MAGIC = b"\x89MCAP0\r\n"


def _typestore():  # type: ignore[no-untyped-def]
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def mutated(dst: Path, topic: str, change: Callable[[object], None]) -> Path:
    """The fixture with every message of ``topic`` changed by ``change`` (in place on the
    rosbags message)."""
    ts = _typestore()
    with open(FIXTURE, "rb") as f, open(dst, "wb") as out:
        reader = make_reader(f)
        w = Writer(out)
        w.start(profile="ros2", library="test")
        sids: dict[int, int] = {}
        cids: dict[int, int] = {}
        for md in reader.iter_metadata():
            w.add_metadata(md.name, dict(md.metadata))
        for schema, ch, m in reader.iter_messages():
            if schema.id not in sids:
                sids[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if ch.id not in cids:
                cids[ch.id] = w.register_channel(ch.topic, ch.message_encoding, sids[schema.id])
            data = m.data
            if ch.topic == topic:
                msg = ts.deserialize_cdr(data, schema.name)
                change(msg)
                data = ts.serialize_cdr(msg, schema.name)
            w.add_message(cids[ch.id], log_time=m.log_time, data=data,
                          publish_time=m.publish_time)
        w.finish()
    return dst


def _nan_k(msg) -> None:  # type: ignore[no-untyped-def]
    msg.k = msg.k.copy()
    msg.k[2] = math.nan


def _big_endian(msg) -> None:  # type: ignore[no-untyped-def]
    msg.is_bigendian = 1


def _short_positions(msg) -> None:  # type: ignore[no-untyped-def]
    msg.position = msg.position[:5].copy()


def _nan_joint(msg) -> None:  # type: ignore[no-untyped-def]
    msg.position = msg.position.copy()
    msg.position[3] = math.nan


def _huge_joint(msg) -> None:  # type: ignore[no-untyped-def]
    msg.position = msg.position.copy()
    msg.position[0] = 1e300


def _zero_quaternion(msg) -> None:  # type: ignore[no-untyped-def]
    r = msg.transforms[0].transform.rotation
    r.x = r.y = r.z = r.w = 0.0


def _huge_quaternion(msg) -> None:  # type: ignore[no-untyped-def]
    r = msg.transforms[0].transform.rotation
    r.x, r.y, r.z, r.w = 1e200, 0.0, 0.0, 0.0  # finite, but its plain norm overflows


def _nan_quaternion(msg) -> None:  # type: ignore[no-untyped-def]
    msg.transforms[0].transform.rotation.w = math.nan


def _huge_image(msg) -> None:  # type: ignore[no-untyped-def]
    msg.width = msg.height = 12000
    msg.step = 24000


CASES = {
    "nan-K": ("/camera/depth/camera_info", _nan_k, "K: not finite"),
    "big-endian-depth": ("/camera/depth/image_raw", _big_endian, "big-endian"),
    "5-positions-for-15-names": ("/joint_states", _short_positions, "5 positions for 15"),
    "nan-joint": ("/joint_states", _nan_joint, "position: not finite"),
    "absurd-joint": ("/joint_states", _huge_joint, "MAX_JOINT_ABS"),
    "zero-quaternion-tf-static": ("/tf_static", _zero_quaternion, "zero quaternion"),
    "huge-quaternion-tf-static": ("/tf_static", _huge_quaternion, "quaternion norm 1e+200"),
    "nan-quaternion-tf-static": ("/tf_static", _nan_quaternion, "rotation: not finite"),
    "12000x12000-depth": ("/camera/depth/image_raw", _huge_image, "MAX_IMAGE_PIXELS"),
}


#: the cases also replayed (each reader path once: camera model, joint states, transforms,
#: depth frames); filter and doctor run on every case
REPLAYED = ("nan-K", "5-positions-for-15-names", "zero-quaternion-tf-static",
            "big-endian-depth")


def _run(args: list[str], monkeypatch: pytest.MonkeyPatch,
         capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["hri", *args])
    code = common.run(hri)
    out = capsys.readouterr()
    return code, out.out, out.err


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err and not err.startswith("\n"), err
    return lines[0]


@pytest.fixture(scope="module")
def bad_logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("bad")
    return {name: mutated(d / f"{name}.mcap", topic, fn)
            for name, (topic, fn, _) in CASES.items()}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_value_refused_by_filter_replay_doctor(case: str, bad_logs: dict[str, Path],
                                                   tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    path = bad_logs[case]
    topic, _, pattern = CASES[case]
    before = path.read_bytes()
    code, _, err = _run(["filter", str(path), "--max-frames", "2", "--json"], monkeypatch,
                        capsys)
    line = _one_line(err)
    assert code == 2 and str(path) in line and pattern in line, line
    if case in REPLAYED:
        code, _, err = _run(["replay", str(path), "--end", "0.2", "-o", str(tmp_path / "r"),
                             "--no-figures", "--no-mcap"], monkeypatch, capsys)
        line = _one_line(err)
        assert code == 2 and str(path) in line and pattern in line, line
        assert not (tmp_path / "r").exists()
    # the report the command computes (one doctor run serves both checks)
    reports = []

    def recording(*args, **kwargs):  # type: ignore[no-untyped-def]
        reports.append(doctor(*args, **kwargs))
        return reports[-1]

    monkeypatch.setattr("hri_tools.logs.doctor.doctor", recording)
    code, _, err = _run(["doctor", str(path)], monkeypatch, capsys)
    [report] = reports
    values = next(c for c in report.checks if c.name == "values")
    assert report.failed and values.status == "failed" and topic in values.detail, values
    assert pattern in values.detail
    line = _one_line(err)  # exit 2 as the other commands: the values are bad input
    assert code == 2 and "values" in line and pattern in line and str(path) in line
    assert path.read_bytes() == before  # inputs never modified


def test_reader_error_holds_its_context(bad_logs: dict[str, Path]) -> None:
    with LogReader(bad_logs["nan-K"]) as r, pytest.raises(LogValueError) as exc:
        r.image_camera()
    assert exc.value.topic == "/camera/depth/camera_info" and exc.value.field == "K"
    assert exc.value.path == bad_logs["nan-K"] and exc.value.log_time_ns is not None


def _fixture_with(offset_bytes: Callable[[bytearray, int], None], dst: Path) -> Path:
    data = bytearray(FIXTURE.read_bytes())
    (hlen,) = struct.unpack_from("<Q", data, 9)
    offset_bytes(data, 8 + 9 + hlen)  # the first record after the header
    dst.write_bytes(bytes(data))
    return dst


def _claims_2_40(data: bytearray, pos: int) -> None:
    data[pos + 1:pos + 9] = struct.pack("<Q", 2 ** 40)


def _random_bytes(data: bytearray, pos: int) -> None:
    rng = random.Random(7)
    data[pos:pos + 4096] = bytes(rng.randrange(256) for _ in range(4096))


@pytest.mark.parametrize("make", ["claims-2^40", "random-after-header", "random-after-magic",
                                  "huge-chunk"])
def test_corrupt_lengths_are_one_line_format_errors(make: str, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]
                                                    ) -> None:
    p = tmp_path / f"{make}.mcap"
    if make == "claims-2^40":
        _fixture_with(_claims_2_40, p)
    elif make == "random-after-header":
        _fixture_with(_random_bytes, p)
    elif make == "random-after-magic":
        rng = random.Random(3)
        p.write_bytes(MAGIC + bytes(rng.randrange(256) for _ in range(20000)))
    else:  # a chunk whose uncompressed size claims 2^40 (summary and record agree)
        data = bytearray(FIXTURE.read_bytes())
        with LogReader(FIXTURE) as r:
            ci = r.index.chunk_indexes[0]
        struct.pack_into("<Q", data, ci.chunk_start_offset + 9 + 16, 2 ** 40)
        p.write_bytes(bytes(data))
    with pytest.raises(LogFormatError), LogReader(p) as r:
        list(r.messages())
    for args in (["info", str(p)], ["filter", str(p), "--max-frames", "1"],
                 ["replay", str(p), "--end", "0.1", "-o", str(tmp_path / "r")]):
        code, _, err = _run(args, monkeypatch, capsys)
        line = _one_line(err)
        assert code == 2 and str(p) in line, (args, line)
        assert "MemoryError" not in line and "OverflowError" not in line
    code, _, err = _run(["doctor", str(p)], monkeypatch, capsys)
    assert code in (1, 2)
    _one_line(err)


def test_caps_are_named_constants() -> None:
    assert val.MAX_IMAGE_PIXELS >= 640 * 480 and val.MAX_RECORD_BYTES >= 1 << 26
    with pytest.raises(val.BadValueError, match="MAX_IMAGE_PIXELS"):
        val.image_size(12000, 12000)
    with pytest.raises(val.BadValueError, match="MAX_CHUNK_BYTES"):
        val.chunk_size(2 ** 40)
    val.joint_arrays(("a", "b"), np.zeros(2), np.zeros(0))
    with pytest.raises(val.BadValueError, match="velocity"):
        val.joint_arrays(("a", "b"), np.zeros(2), np.zeros(3))


def test_claimed_sizes_stay_within_a_memory_limit(tmp_path: Path) -> None:
    """The one real subprocess: `hri info` and `hri doctor` on a record claiming 2^40
    bytes and on random bytes after the magic, under a 1 GiB address-space limit."""
    import resource
    import subprocess

    hri_bin = Path(sys.executable).with_name("hri")

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    probe = subprocess.run([sys.executable, "-c", "bytearray(1 << 31)"], capture_output=True,
                           timeout=60, preexec_fn=limit)
    assert probe.returncode != 0  # the limit is real: 2 GiB cannot be had under it
    big = _fixture_with(_claims_2_40, tmp_path / "big.mcap")
    rng = random.Random(11)
    noise = tmp_path / "noise.mcap"
    noise.write_bytes(MAGIC + bytes(rng.randrange(256) for _ in range(50000)))
    for p in (big, noise):
        for cmd, want in (("info", 2), ("doctor", 1)):
            proc = subprocess.run([str(hri_bin), cmd, str(p)], capture_output=True, text=True,
                                  timeout=120, preexec_fn=limit)
            assert proc.returncode == want, proc.stderr
            line = _one_line(proc.stderr)
            assert str(p) in line and "MemoryError" not in proc.stderr


@pytest.mark.parametrize("q", [(1e200, 0.0, 0.0, 0.0), (1e-200, 0.0, 0.0, 0.0),
                               (0.0, 0.0, 0.0, 0.0), (2e6, 0.0, 0.0, 0.0)])
def test_quaternion_norm_is_scaled_and_bounded(q: tuple[float, ...]) -> None:
    """The norm neither overflows (1e200) nor underflows (1e-200) before the bounds."""
    with pytest.raises(val.BadValueError, match=r"quaternion norm|zero quaternion"):
        val.pose7((0.0, 0.0, 0.0, *q))
    assert val.pose7((0.0, 0.0, 0.0, 3e5, 0.0, 0.0, 4e5)) == 5e5  # accepted, its norm
    assert val.pose7((0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-6)) == 1e-6  # the lower bound


def test_a_decoder_value_error_is_a_one_line_format_error(monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    from hri_tools.logs import reader as rd

    def boom(*_: object, **__: object) -> None:
        raise ValueError("unexpected")

    monkeypatch.setattr(rd, "decode_checked", boom)
    with LogReader(FIXTURE) as r, pytest.raises(LogFormatError) as exc:
        next(r.decoded("/tf_static"))
    msg = str(exc.value)
    assert "\n" not in msg and str(FIXTURE) in msg and "/tf_static" in msg
    assert "log time" in msg and "unexpected" in msg
