"""``hri info`` describes any CameraInfo, from a log written by the official ``mcap``
writer with ``mcap_ros2``: a fisheye (``equidistant``, D ≠ 0) lens is listed with its
model and D and marked not readable, not an error (so is an ROI beyond the sensor);
K, binning and ROI as logged."""

from __future__ import annotations

import json

import pytest

from hri_tools.logs.info import log_info
from tests.logs.test_logs_camera_info_binning import CX, CY, FX, FY, INFO, H, W, write_camera_log

FISHEYE_D = (0.11, -0.03, 0.004, -0.001)


def test_info_lists_a_fisheye_camera_as_not_supported(tmp_path) -> None:
    path = write_camera_log(tmp_path / "f.mcap", model="equidistant", d=FISHEYE_D)
    info = log_info(path)
    (c,) = info.cameras
    assert c.topic == INFO and c.distortion_model == "equidistant"
    assert c.distortion == list(FISHEYE_D)
    assert (c.width, c.height, c.fx, c.fy, c.cx, c.cy) == (W, H, FX, FY, CX, CY)
    assert c.readable is False
    assert "not supported" in c.refused and INFO in c.refused
    assert "\n" not in c.refused


def test_info_json_carries_the_lens_binning_and_roi(hri_cli, tmp_path) -> None:
    path = write_camera_log(tmp_path / "f.mcap", model="equidistant", d=FISHEYE_D,
                            binning=(2, 2), roi=(0, 0, 0, 0, False))
    code, out, err = hri_cli("info", path, "--json")
    assert code == 0, err
    (c,) = json.loads(out)["cameras"]
    assert c["distortion_model"] == "equidistant" and c["distortion"] == list(FISHEYE_D)
    assert c["readable"] is False and "not supported" in c["refused"]
    assert c["binning"] == [2, 2]
    assert c["roi"] == {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0,
                        "do_rectify": False}
    assert (c["width"], c["height"], c["fx"]) == (W // 2, H // 2, FX / 2)


@pytest.mark.parametrize(("model", "d"), [("plumb_bob", (-0.2, 0.05, 0.001, -0.0005, 0.0)),
                                          ("plumb_bob", ()), ("rational_polynomial",
                                                              (0.1, 0.0, 0.0, 0.0, 0.0, 0.2,
                                                               0.0, 0.0))])
def test_info_table_shows_the_model_and_d(hri_cli, monkeypatch, tmp_path, model, d) -> None:
    from cli import common

    monkeypatch.setattr(common.console, "width", 200)  # no wrapped cells
    path = write_camera_log(tmp_path / "p.mcap", model=model, d=d)
    code, out, err = hri_cli("info", path)
    assert code == 0, err
    assert ("none" in out) if not any(d) else (model in out and str(d[0]) in out)
    (c,) = log_info(path).cameras
    assert c.readable and c.refused == ""


def test_info_describes_a_camera_it_refuses(tmp_path) -> None:
    path = write_camera_log(tmp_path / "r.mcap", roi=(40, 0, 10, 30, False), image_size=(8, 8))
    (c,) = log_info(path).cameras
    assert c.readable is False and "roi" in c.refused and INFO in c.refused
    assert (c.width, c.height, c.fx, c.cx) == (W, H, FX, CX)  # K as logged
    assert c.roi["x_offset"] == 40 and c.roi["width"] == 30


def test_info_table_marks_a_fisheye_as_not_supported(hri_cli, monkeypatch, tmp_path) -> None:
    from cli import common

    monkeypatch.setattr(common.console, "width", 300)  # no wrapped cells
    path = write_camera_log(tmp_path / "f.mcap", model="equidistant", d=FISHEYE_D)
    code, out, err = hri_cli("info", path)
    assert code == 0, err
    assert "equidistant" in out and "(not supported:" in out
