"""A blind scene never reports success: a log whose CameraInfo has NaN in K (what
``hri record --config`` with ``cx: .nan`` used to write; built here with the official
mcap writer) and a ``k_p: .inf`` configuration are refused by filter, replay, doctor
and config check."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import pytest

from hri_tools import config as cfg
from tests.faults.conftest import FIXTURES, digests


def _nan_cx(src: Path, out: Path, topic: str = "/camera/depth/camera_info") -> None:
    """Copy ``src`` with the official mcap library, cx = NaN in every CameraInfo of
    ``topic`` (K and P): the log another writer could produce."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    cx = struct.pack("<d", cfg.Config().sensor.depth.cx)
    nan = struct.pack("<d", math.nan)
    with open(src, "rb") as fi, open(out, "wb") as fo:
        reader = make_reader(fi)
        header = reader.get_header()
        w = Writer(fo)
        w.start(profile=header.profile, library=header.library)
        for m in reader.iter_metadata():
            w.add_metadata(m.name, m.metadata)
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        patched = 0
        for schema, channel, msg in reader.iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding,
                                                       schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id],
                    channel.metadata)
            data = msg.data
            if channel.topic == topic:
                assert cx in data
                data = data.replace(cx, nan)
                patched += 1
            w.add_message(channels[channel.id], msg.log_time, data, msg.publish_time,
                          msg.sequence)
        w.finish()
    assert patched > 0


@pytest.fixture(scope="module")
def nan_intrinsics_log(tmp_path_factory) -> Path:
    """A bundled log whose depth CameraInfo has cx = NaN (our writer refuses to write
    one; the official mcap writer writes it)."""
    out = tmp_path_factory.mktemp("nan") / "nan_k.mcap"
    _nan_cx(FIXTURES / "static_obstacles.mcap", out)
    return out


def test_record_refuses_the_nan_config(hri, tmp_path):
    f = tmp_path / "nan.yaml"
    f.write_text("sensor:\n  depth:\n    cx: .nan\n")
    hri("record", "--scenario", "sim1", "--config", f, "-o", tmp_path / "r.mcap").one_line(
        2, "nan.yaml", "sensor.depth.cx")
    assert not (tmp_path / "r.mcap").exists()


@pytest.mark.parametrize(("args", "code"), [
    (("filter", "{log}"), 2),
    (("filter", "{log}", "-o", "{tmp}/f.mcap"), 2),
    (("replay", "{log}", "--no-figures", "-o", "{tmp}/rep"), 2),
    (("doctor", "{log}"), 2),  # a failed values check: refused as bad input (docs: exit 2)
])
def test_nan_intrinsics_log_is_refused(hri, tmp_path, nan_intrinsics_log, args, code):
    before = digests([nan_intrinsics_log])
    r = hri(*[a.format(log=nan_intrinsics_log, tmp=tmp_path) for a in args])
    r.one_line(code, "nan_k.mcap")
    assert "completed" not in r.out
    assert digests([nan_intrinsics_log]) == before
    assert not (tmp_path / "f.mcap").exists() and not (tmp_path / "rep").exists()


@pytest.mark.parametrize("command", [
    ("config", "check", "{f}"),
    ("filter", "{log}", "--config", "{f}"),
    ("replay", "{log}", "--config", "{f}", "--no-figures", "-o", "{tmp}/rep"),
])
def test_infinite_gain_is_refused(hri, tmp_path, log_copy, command):
    f = tmp_path / "kp.yaml"
    f.write_text("controller:\n  k_p: .inf\n")
    hri(*[a.format(f=f, log=log_copy, tmp=tmp_path) for a in command]).one_line(
        2, "kp.yaml", "controller.k_p")
    assert not (tmp_path / "rep").exists()
