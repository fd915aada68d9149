"""hri info / doctor / convert: output, JSON, exit codes; every bad input is one line, no
traceback, non-zero exit."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from cli import common
from cli.main import hri
from hri_tools.logs import LogReader, LogWriter


def run(args: list[str], monkeypatch, capsys) -> tuple[int, str, str]:  # type: ignore[no-untyped-def]
    monkeypatch.setattr(sys, "argv", ["hri", *args])
    code = common.run(hri)
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_info_table_and_json(sample_log, monkeypatch, capsys, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path, exp = sample_log
    code, out, _ = run(["info", str(path)], monkeypatch, capsys)
    assert code == 0 and "/joint_states" in out and "16UC1" in out and "Camera models" in out
    png = tmp_path / "t.png"
    code, out, _ = run(["info", str(path), "--json", "--plot", str(png)], monkeypatch, capsys)
    assert code == 0 and png.read_bytes()[:4] == b"\x89PNG"
    data = json.loads(out)
    topics = {t["topic"]: t for t in data["topics"]}
    assert topics["/joint_states"]["count"] == len(exp.joints)
    assert topics["/joint_states"]["rate_hz"] == pytest.approx(100.0, rel=1e-6)
    assert topics["/camera/depth/image_raw"]["rate_hz"] == pytest.approx(30.0, rel=1e-3)
    assert topics["/camera/depth/image_raw"]["encoding"] == "16UC1"
    assert topics["/camera/depth/image_raw"]["bytes"] >= sum(d.nbytes for _, d in exp.depth)
    assert {c["topic"]: c["fx"] for c in data["cameras"]}["/camera/depth/camera_info"] == 28.8
    assert len(data["joint_names"]) == 15 and data["metadata"]["hri"]["scenario"] == "unit"
    assert data["duration_s"] == pytest.approx((data["end_ns"] - data["start_ns"]) / 1e9)


def test_doctor_good_log(sample_log, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    path, _ = sample_log
    code, out, err = run(["doctor", str(path)], monkeypatch, capsys)
    assert code == 0 and "passed" in out and "failed" not in out and err == ""
    code, out, _ = run(["doctor", str(path), "--json"], monkeypatch, capsys)
    assert code == 0 and json.loads(out)["failed"] is False


def _empty(path: Path) -> None:
    LogWriter(path).close()


def _not_mcap(path: Path) -> None:
    path.write_bytes(b"#ROSBAG V2.0\n" + bytes(100))


def _no_info(path: Path) -> None:
    with LogWriter(path) as w:
        w.write_depth(0, np.zeros((3, 4), np.uint16))


def _bad_encoding(path: Path) -> None:
    from hri_tools.geometry import PinholeCamera
    from hri_tools.logs import cdr_encode as cdr
    from hri_tools.logs import schemas as sch

    with LogWriter(path) as w:
        w.write_camera_info(0, PinholeCamera(4, 3, 5, 5, 2, 1), sch.DEPTH_FRAME,
                            sch.DEPTH_INFO_TOPIC)
        w._write(sch.DEPTH_TOPIC, sch.IMAGE, 0, None, cdr.image, 0, sch.DEPTH_FRAME,
                 np.zeros((3, 8), np.uint8), "yuv422")


@pytest.mark.parametrize(("make", "info_code", "doctor_code", "pattern"), [
    (_not_mcap, 2, 2, "not an MCAP file"),
    (_empty, 2, 1, "empty|messages"),
    (_no_info, 0, 1, "camera_info"),
    (_bad_encoding, 0, 1, "encodings"),
])
def test_bad_inputs(tmp_path: Path, monkeypatch, capsys, make, info_code: int,  # type: ignore[no-untyped-def]
                    doctor_code: int, pattern: str) -> None:
    path = tmp_path / "bad.mcap"
    make(path)
    code, _, err = run(["info", str(path)], monkeypatch, capsys)
    assert code == info_code
    if code:
        assert "bad.mcap" in one_line(err)
    code, _, err = run(["doctor", str(path)], monkeypatch, capsys)
    assert code == doctor_code
    import re

    assert re.search(pattern, one_line(err))


@pytest.mark.parametrize("fraction", [0.004, 0.25, 0.5, 0.75, 0.999])
def test_truncated_log_is_one_line(sample_log, tmp_path: Path, monkeypatch, capsys,  # type: ignore[no-untyped-def]
                                   fraction: float) -> None:
    path, _ = sample_log
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:max(int(len(data) * fraction), 9)])
    code, _, err = run(["info", str(cut)], monkeypatch, capsys)
    assert code == 2 and "cut.mcap" in one_line(err)
    code, out, err = run(["doctor", str(cut), "--recover", str(tmp_path / "fixed.mcap")],
                         monkeypatch, capsys)
    assert code == 1 and "checks failed" in one_line(err) and "recovered" in out
    with LogReader(tmp_path / "fixed.mcap") as r:
        assert r.metadata["hri_recovery"]["source"] == "cut.mcap"


def test_bad_crc_is_reported(tmp_path: Path, monkeypatch, capsys, logkit) -> None:  # type: ignore[no-untyped-def]
    good = tmp_path / "good.mcap"
    logkit.write(good, n_frames=6, chunk_size=6_000, compression="")
    with LogReader(good) as r:
        ci = r.index.chunk_indexes[2]
    data = bytearray(good.read_bytes())
    data[ci.chunk_start_offset + ci.chunk_length - 50] ^= 0x55
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    code, out, err = run(["doctor", str(bad), "--json"], monkeypatch, capsys)
    assert code == 1 and "chunk CRCs" in one_line(err)
    rep = json.loads(out)
    assert next(c for c in rep["checks"] if c["name"] == "chunk CRCs")["status"] == "failed"


def test_convert_cli_errors(tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"junk")
    code, _, err = run(["convert", str(junk), str(tmp_path / "o.mcap")], monkeypatch, capsys)
    assert code == 2 and "junk.bag" in one_line(err)
    code, _, err = run(["convert", str(junk), str(tmp_path / "o.mcap"), "--map", "bad"],
                       monkeypatch, capsys)
    assert code == 2 and "--map" in one_line(err)
    code, _, err = run(["info", str(tmp_path / "missing.mcap")], monkeypatch, capsys)
    assert code == 2 and "no such log file" in one_line(err)
