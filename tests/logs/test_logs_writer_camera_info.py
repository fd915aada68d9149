"""LogWriter's CameraInfo keeps a distorted camera's model and D (a filtered log of a
distorted image must not claim a pinhole); a pinhole camera writes plumb_bob zeros."""

from __future__ import annotations

import numpy as np

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.distortion import DistortedCamera
from hri_tools.logs import LogReader, LogWriter

D = (0.12, -0.25, 0.001, -0.0008, 0.09)


def _round_trip(tmp_path, camera, **kw):
    path = tmp_path / "cam.mcap"
    with LogWriter(path) as w:
        w.write_camera_info(1_000, camera, "cam_optical", "/cam/camera_info", **kw)
    with LogReader(path) as r:
        msg = next(m for _, m in r.decoded("/cam/camera_info"))
    return msg


def test_distorted_camera_writes_its_own_model_and_coefficients(tmp_path):
    cam = DistortedCamera(320, 240, 280.0, 281.0, 159.5, 119.5, model="plumb_bob", d=D)
    msg = _round_trip(tmp_path, cam)
    assert msg.distortion_model == "plumb_bob"
    np.testing.assert_array_equal(np.asarray(msg.d), D)


def test_rational_polynomial_model_is_kept(tmp_path):
    d8 = (0.1, -0.2, 0.001, 0.002, 0.03, 0.01, -0.02, 0.005)
    cam = DistortedCamera(64, 48, 60.0, 60.0, 31.5, 23.5, model="rational_polynomial", d=d8)
    msg = _round_trip(tmp_path, cam)
    assert msg.distortion_model == "rational_polynomial"
    np.testing.assert_array_equal(np.asarray(msg.d), d8)


def test_pinhole_camera_writes_plumb_bob_zeros(tmp_path):
    msg = _round_trip(tmp_path, PinholeCamera(64, 48, 60.0, 60.0, 31.5, 23.5))
    assert msg.distortion_model == "plumb_bob"
    np.testing.assert_array_equal(np.asarray(msg.d), np.zeros(5))


def test_explicit_coefficients_override_the_camera(tmp_path):
    cam = DistortedCamera(64, 48, 60.0, 60.0, 31.5, 23.5, model="plumb_bob", d=D)
    msg = _round_trip(tmp_path, cam, distortion=np.zeros(5), distortion_model="plumb_bob")
    np.testing.assert_array_equal(np.asarray(msg.d), np.zeros(5))
