"""``hri calibrate`` with the topic options: the calibration fixture (its first
seconds) under RealSense topic names gives the same extrinsics as under its own; the
RGB options are calibrate's only; calibration's depth is read as the filter reads it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap_copy import copy_log

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "fixtures" / "calibration.mcap"
RENAME = {"/camera/rgb/image_raw": "/camera/color/image_raw",
          "/camera/rgb/camera_info": "/camera/color/camera_info",
          "/camera/depth/image_raw": "/camera/depth/image_rect_raw",
          "/joint_states": "/arm/joint_states"}


#: The calibration fixture's first seconds (about 60 of its 271 observations).
WINDOW_S = 2.0


def test_calibrate_reads_renamed_topics(hri_cli, tmp_path) -> None:
    """On the fixture's first :data:`WINDOW_S` s (each calibration costs about its
    length; the claim does not need all of it): the copy under RealSense names, read
    through the topic options, gives the same observations and extrinsics as the
    copy under the default names; without the options the default names are missing
    (the error names the option), and ``--rgb-info-topic`` is used."""
    source = copy_log(FIXTURE, tmp_path / "calibration_start.mcap", first_s=WINDOW_S)
    renamed = tmp_path / "realsense_names.mcap"
    maps = [a for old, new in RENAME.items() for a in ("--map", f"{old}={new}")]
    code, _, err = hri_cli("convert", source, renamed, *maps)
    assert code == 0, err
    code, out, err = hri_cli("calibrate", source, "--json")
    assert code == 0, err
    want = json.loads(out)
    code, _, err = hri_cli("calibrate", renamed, "--json")  # the default names: not there
    assert code == 2 and "/camera/color/image_raw" in err and "--rgb-topic" in err
    code, out, err = hri_cli("calibrate", renamed, "--rgb-topic", "/camera/color/image_raw",
                             "--depth-topic", "/camera/depth/image_rect_raw",
                             "--joints-topic", "/arm/joint_states", "--json")
    assert code == 0, err
    got = json.loads(out)
    assert got["n_observations"] == want["n_observations"] > 3
    assert got["T_bd"] == want["T_bd"]
    code, _, err = hri_cli("calibrate", renamed, "--rgb-topic", "/camera/color/image_raw",
                           "--rgb-info-topic", "/camera/color/no_info",
                           "--depth-topic", "/camera/depth/image_rect_raw",
                           "--joints-topic", "/arm/joint_states", "--json")
    assert code == 2 and "/camera/color/no_info" in err  # the option is used


@pytest.mark.parametrize("command", ["filter", "replay"])
def test_the_rgb_options_are_calibrates_only(hri_cli, command) -> None:
    """filter and replay read no RGB: --rgb-topic is not offered (not accepted and
    ignored)."""
    code, _, err = hri_cli(command, FIXTURE, "--rgb-topic", "/camera/rgb/image_raw")
    assert code == 2 and "--rgb-topic" in err


def _depth_log(path: Path, encoding: str, array: np.ndarray) -> Path:
    from hri_tools.logs import LogWriter

    with LogWriter(path) as w:
        w.write_image("/camera/depth/image_raw", 1_000, "camera_depth_optical_frame", array,
                      encoding)
    return path


def _depths_seen(path: Path, monkeypatch, depth_scale: float | None) -> list[np.ndarray]:
    """The depth images (m) calibration's depth fit receives for one usable frame."""
    from hri_tools.calibration import log_frames
    from hri_tools.geometry.camera import PinholeCamera
    from hri_tools.logs import LogReader

    seen: list[np.ndarray] = []
    real = log_frames.target_from_depth

    def spy(depth, *args, **kwargs):
        seen.append(np.array(depth, dtype=float))
        return real(depth, *args, **kwargs)

    monkeypatch.setattr(log_frames, "target_from_depth", spy)
    cam = PinholeCamera(8, 6, 5.0, 5.0, 3.5, 2.5)
    table = log_frames.FrameTable(np.array([1_000], dtype=np.int64),
                                  np.array([[3.5, 2.5, 4.0]]), [""])
    with LogReader(path) as r:
        log_frames.depth_fixes(r, "/camera/depth/image_raw", cam, cam, np.eye(4), table,
                               0.02, 1_000_000, (0.0012, 0.0019), depth_scale=depth_scale)
    return seen


def test_calibration_reads_depth_as_the_filter_does(tmp_path, monkeypatch) -> None:
    """Calibration's depth goes through hri_tools.logs.images.depth_array (the filter's
    reader): 32FC1 readings ≤ 0 or not finite are no reading (0), 16UC1 takes the
    depth scale, and a depth scale on 32FC1 metres is refused, not ignored."""
    from hri_tools.errors import InputError

    metres = np.full((6, 8), 0.8, dtype=np.float32)
    metres[0, :3] = [-0.5, np.nan, np.inf]
    path = _depth_log(tmp_path / "f32.mcap", "32FC1", metres)
    (got,) = _depths_seen(path, monkeypatch, None)
    want = np.where(np.isfinite(metres) & (metres > 0), metres, 0).astype(float)
    np.testing.assert_array_equal(got, want)
    with pytest.raises(InputError, match="32FC1"):
        _depths_seen(path, monkeypatch, 0.001)
    raw = np.full((6, 8), 3200, dtype=np.uint16)  # 0.25 mm units: 0.8 m
    path = _depth_log(tmp_path / "u16.mcap", "16UC1", raw)
    (got,) = _depths_seen(path, monkeypatch, 0.00025)
    np.testing.assert_allclose(got, 0.8, rtol=1e-6)
