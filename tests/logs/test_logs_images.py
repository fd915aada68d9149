"""Depth encodings (16UC1 mm or scaled, 32FC1 m, big-endian) and camera models from
CameraInfo (pinhole, distorted, refused)."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.distortion import DistortedCamera
from hri_tools.logs.cdr_decode import CameraInfoMsg, ImageMsg
from hri_tools.logs.errors import LogTopicError
from hri_tools.logs.images import camera_model, depth_array

TOPIC = "/camera/depth/image_rect_raw"


def _image(a: np.ndarray, encoding: str, big: bool = False) -> ImageMsg:
    h, w = a.shape
    data = np.ascontiguousarray(a.astype(a.dtype.newbyteorder(">" if big else "<")))
    return ImageMsg(7, "cam", h, w, encoding, big, w * a.dtype.itemsize,
                    memoryview(data.tobytes()))


def _info(model: str, d, K=None) -> CameraInfoMsg:
    K = np.array([[380.0, 0, 320.5], [0, 381.0, 240.5], [0, 0, 1]]) if K is None else K
    return CameraInfoMsg(7, "cam", 480, 640, model, np.asarray(d, dtype=float), K, np.eye(3),
                         np.hstack([K, np.zeros((3, 1))]))


RAW = np.array([[0, 1, 1000], [4000, 65535, 12]], dtype=np.uint16)


@pytest.mark.parametrize("scale", [None, 0.001])
def test_16uc1_millimetres_is_the_message_itself(scale: float | None) -> None:
    msg = _image(RAW, "16UC1")
    a = depth_array(msg, TOPIC, depth_scale=scale)
    assert a.dtype == np.uint16 and not a.flags.writeable and not a.flags.owndata
    np.testing.assert_array_equal(a, RAW)


def test_16uc1_with_a_scale_is_float_metres() -> None:
    a = depth_array(_image(RAW, "16UC1"), TOPIC, depth_scale=0.00025)
    assert a.dtype == np.float32 and not a.flags.writeable
    np.testing.assert_allclose(a, RAW.astype(float) * 0.00025, rtol=1e-7)
    assert a[0, 0] == 0  # no reading stays no reading


def test_32fc1_metres_with_no_readings_as_zero() -> None:
    m = np.array([[1.5, np.nan, np.inf], [-np.inf, -0.2, 0.0]], dtype=np.float32)
    a = depth_array(_image(m, "32FC1"), TOPIC)
    assert a.dtype == np.float32 and not a.flags.writeable
    np.testing.assert_array_equal(a, [[1.5, 0, 0], [0, 0, 0]])
    clean = np.array([[1.5, 2.0]], dtype=np.float32)
    b = depth_array(_image(clean, "32FC1"), TOPIC)
    assert not b.flags.owndata  # nothing to replace: the message itself
    np.testing.assert_array_equal(b, clean)


@pytest.mark.parametrize("enc, a", [("16UC1", RAW), ("32FC1", np.array([[1.25, 3.5]],
                                                                       dtype=np.float32))])
def test_big_endian_is_swapped(enc: str, a: np.ndarray) -> None:
    got = depth_array(_image(a, enc, big=True), TOPIC)
    assert got.dtype.isnative and not got.flags.writeable
    np.testing.assert_array_equal(got, a)


@pytest.mark.parametrize("enc, scale, says", [
    ("rgb8", None, "is not 16UC1 millimetres"),
    ("yuv422", None, "unknown depth encoding"),
    ("16UC1", 0.0, "must be a finite number > 0"),
    ("16UC1", float("nan"), "must be a finite number > 0"),
    ("32FC1", 0.001, "does not apply"),
])
def test_bad_depth_is_refused_naming_the_topic(enc: str, scale, says: str) -> None:
    a = np.zeros((2, 2), dtype=np.float32 if enc == "32FC1" else np.uint16)
    msg = _image(a, enc) if enc != "rgb8" else ImageMsg(0, "c", 2, 2, "rgb8", False, 6,
                                                        memoryview(bytes(12)))
    with pytest.raises(LogTopicError, match=says) as exc:
        depth_array(msg, TOPIC, depth_scale=scale)
    assert str(exc.value).startswith(TOPIC) and "\n" not in str(exc.value)


@pytest.mark.parametrize("model, d", [("plumb_bob", np.zeros(5)), ("", []),
                                      ("rational_polynomial", np.zeros(8))])
def test_zero_distortion_gives_a_pinhole(model: str, d) -> None:
    cam = camera_model(_info(model, d), "/info").camera
    assert type(cam) is PinholeCamera
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (380.0, 381.0, 320.5, 240.5)


@pytest.mark.parametrize("model, d", [
    ("plumb_bob", [0.12, -0.25, 0.001, -0.0008, 0.09]),
    ("rational_polynomial", [0.3, -0.1, 0.001, 0.0, 0.02, 0.2, -0.02, 0.004])])
def test_known_distortion_gives_a_distorted_camera(model: str, d) -> None:
    cm = camera_model(_info(model, d), "/info")
    cam = cm.camera
    assert isinstance(cam, DistortedCamera) and cam.model == model and cam.d == tuple(d)
    assert cm.pinhole == cam.pinhole()


@pytest.mark.parametrize("model, says", [("equidistant", "fisheye"),
                                         ("kannala_brandt", "not supported")])
def test_unknown_distortion_is_refused_when_used(model: str, says: str) -> None:
    cm = camera_model(_info(model, [0.1, 0.01, 0.0, 0.0]), "/camera/depth/camera_info")
    assert cm.pinhole.fx == 380.0  # still listed (hri info)
    with pytest.raises(LogTopicError, match=says) as exc:
        _ = cm.camera
    msg = str(exc.value)
    assert msg.startswith("/camera/depth/camera_info: ") and model in msg and "\n" not in msg


def test_skewed_k_is_refused() -> None:
    K = np.array([[380.0, 0.5, 320.5], [0, 381.0, 240.5], [0, 0, 1]])
    with pytest.raises(LogTopicError, match="skew"):
        camera_model(_info("plumb_bob", np.zeros(5), K), "/info")
