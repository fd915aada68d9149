"""hri doctor's checks: a good log passes everything; each defect fails its own check."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hri_tools.geometry import PinholeCamera
from hri_tools.logs import LogFormatError, LogWriter
from hri_tools.logs import cdr_encode as cdr
from hri_tools.logs import schemas as sch
from hri_tools.logs.doctor import doctor

CAM = PinholeCamera(4, 3, 5.0, 5.0, 2.0, 1.0)


def _status(report, name: str) -> str:  # type: ignore[no-untyped-def]
    return next(c.status for c in report.checks if c.name == name)


def test_good_log_passes_every_check(sample_log) -> None:  # type: ignore[no-untyped-def]
    path, _ = sample_log
    report = doctor(path)
    assert {c.status for c in report.checks} == {"passed"}, report.checks
    names = {c.name for c in report.checks}
    assert names >= {"summary", "data section", "chunk CRCs", "messages", "message counts",
                     "decoding", "monotonic stamps", "encodings", "camera_info",
                     "labels aligned", "joint names /joint_states", "joint coverage",
                     "metadata"}
    assert not report.failed and report.to_dict()["failed"] is False


def _write(path: Path, body) -> Path:  # type: ignore[no-untyped-def]
    with LogWriter(path) as w:
        body(w)
    return path


def _depth(w: LogWriter, t: int, encoding: str = "16UC1", info: bool = True) -> None:
    if info:
        w.write_camera_info(t, CAM, sch.DEPTH_FRAME, sch.DEPTH_INFO_TOPIC)
    a = np.zeros((3, 4), np.uint16 if encoding == "16UC1" else np.uint8)
    w._write(sch.DEPTH_TOPIC, sch.IMAGE, t, None, cdr.image, t, sch.DEPTH_FRAME, a, encoding)


@pytest.mark.parametrize(("defect", "check", "pattern"), [
    ("empty", "messages", "no readable messages"),
    ("no_camera_info", "camera_info", "without camera_info"),
    ("unknown_encoding", "encodings", "unknown encoding 'yuv422'"),
    ("float_depth", "encodings", "'mono8', expected 16UC1"),
    ("size_mismatch", "camera_info", "differs from camera_info"),
    ("backwards", "monotonic stamps", "go backwards on /joint_states"),
    ("names", "joint names /joint_states", "2 different name lists"),
])
def test_each_defect_fails_its_check(tmp_path: Path, defect: str, check: str,
                                     pattern: str) -> None:
    def body(w: LogWriter) -> None:
        if defect == "no_camera_info":
            _depth(w, 0, info=False)
        elif defect == "unknown_encoding":
            _depth(w, 0, "yuv422")
        elif defect == "float_depth":
            _depth(w, 0, "mono8")
        elif defect == "size_mismatch":
            w.write_camera_info(0, PinholeCamera(8, 6, 5, 5, 4, 3), sch.DEPTH_FRAME,
                                sch.DEPTH_INFO_TOPIC)
            w.write_depth(0, np.zeros((3, 4), np.uint16))
        elif defect == "backwards":
            w.write_joint_state(10, ["a"], [0.0])
            w.write_joint_state(5, ["a"], [0.0], log_time_ns=20)
        elif defect == "names":
            w.write_joint_state(0, ["a", "b"], [0.0, 1.0])
            w.write_joint_state(10, ["a", "c"], [0.0, 1.0])

    report = doctor(_write(tmp_path / f"{defect}.mcap", body))
    c = next(c for c in report.checks if c.name == check)
    assert c.status == "failed" and pattern in c.detail, report.checks
    assert report.failed


def test_warnings_do_not_fail(tmp_path: Path) -> None:
    def body(w: LogWriter) -> None:
        w.write_camera_info(0, CAM, sch.DEPTH_FRAME, sch.DEPTH_INFO_TOPIC)
        for k in range(5):
            w.write_depth(k * 33_000_000, np.zeros((3, 4), np.uint16))
        w.write_joint_state(0, ["a"], [0.0])  # only one joint state: frames unmatched
        w.write_joint_state(66_000_000, ["a"], [0.0])

    report = doctor(_write(tmp_path / "w.mcap", body))
    assert _status(report, "joint coverage") == "warned"
    assert _status(report, "joint names /joint_states") == "warned"  # not the URDF joints
    assert not report.failed


def test_not_mcap_is_an_input_error(tmp_path: Path) -> None:
    p = tmp_path / "x.mcap"
    p.write_text("hello, not a log")
    with pytest.raises(LogFormatError, match="not an MCAP file"):
        doctor(p)
