"""CameraInfo binning and ROI, in logs written by the official ``mcap`` writer with
``mcap_ros2``: decoded as ``mcap_ros2`` decodes them, K carried to the image's pixels
(checked by brute force over the sensor pixels each image pixel bins), an ROI beyond
the sensor refused with one line naming the topic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer
from rosbags.typesys import Stores, get_typestore

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.distortion import DistortedCamera
from hri_tools.logs import LogReader
from hri_tools.logs.errors import LogTopicError

W, H = 64, 48  # the sensor (full resolution)
FX, FY, CX, CY = 50.0, 52.0, 31.2, 24.7
INFO = "/camera/depth/camera_info"
DEPTH = "/camera/depth/image_raw"


def write_camera_log(path: Path, *, model: str = "plumb_bob", d=(), binning=(0, 0),
                     roi=(0, 0, 0, 0, False), image_size: tuple[int, int] | None = None
                     ) -> Path:
    """A log of one CameraInfo (the sensor is W × H with K above) and one 16UC1 depth
    image of ``image_size`` (width, height; default the sensor's, binned), written by
    ``mcap_ros2``'s Writer with the ROS 2 Humble message definitions."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    bx, by = max(binning[0], 1), max(binning[1], 1)
    if image_size is None:
        rw, rh = (roi[3], roi[2]) if roi[2] or roi[3] else (W, H)
        image_size = (rw // bx, rh // by)
    iw, ih = image_size
    header = {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": "camera_depth_optical_frame"}
    with open(path, "wb") as f:
        w = Writer(f)
        s_info, s_img = (w.register_msgdef(n, ts.generate_msgdef(n, ros_version=2)[0])
                         for n in ("sensor_msgs/msg/CameraInfo", "sensor_msgs/msg/Image"))
        w.write_message(INFO, s_info, {
            "header": header, "height": H, "width": W, "distortion_model": model,
            "d": [float(x) for x in d], "k": [FX, 0.0, CX, 0.0, FY, CY, 0.0, 0.0, 1.0],
            "r": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
            "p": [FX, 0.0, CX, 0.0, 0.0, FY, CY, 0.0, 0.0, 0.0, 1.0, 0.0],
            "binning_x": binning[0], "binning_y": binning[1],
            "roi": {"x_offset": roi[0], "y_offset": roi[1], "height": roi[2],
                    "width": roi[3], "do_rectify": roi[4]}},
            log_time=1_000_000_000, publish_time=1_000_000_000)
        w.write_message(DEPTH, s_img, {
            "header": header, "height": ih, "width": iw, "encoding": "16UC1",
            "is_bigendian": 0, "step": 2 * iw,
            "data": np.full((ih, iw), 1500, np.uint16).tobytes()},
            log_time=1_000_000_000, publish_time=1_000_000_000)
        w.finish()
    return path


def _reference_message(path: Path):
    with open(path, "rb") as f:
        for _, _, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]) \
                .iter_decoded_messages(topics=[INFO]):
            return msg
    raise AssertionError("no CameraInfo")


CASES = [((0, 0), (0, 0, 0, 0, False)), ((1, 1), (0, 0, H, W, False)),
         ((2, 2), (0, 0, 0, 0, False)), ((2, 3), (6, 4, 30, 40, True)),
         ((1, 1), (10, 3, 21, 33, False)), ((4, 2), (0, 0, 0, 0, False))]


@pytest.mark.parametrize(("binning", "roi"), CASES)
def test_binning_and_roi_decode_as_mcap_ros2_does(tmp_path, binning, roi) -> None:
    path = write_camera_log(tmp_path / "c.mcap", binning=binning, roi=roi)
    ref = _reference_message(path)
    with LogReader(path) as r:
        _, msg = next(r.decoded(INFO))
    assert (msg.binning_x, msg.binning_y) == (ref.binning_x, ref.binning_y)
    assert tuple(msg.roi) == (ref.roi.x_offset, ref.roi.y_offset, ref.roi.height,
                              ref.roi.width, ref.roi.do_rectify)
    np.testing.assert_array_equal(msg.K.ravel(), ref.k)
    np.testing.assert_array_equal(msg.P.ravel(), ref.p)


@pytest.mark.parametrize(("binning", "roi"), CASES)
def test_each_image_pixel_sees_the_mean_ray_of_the_sensor_pixels_it_bins(tmp_path, binning,
                                                                          roi) -> None:
    """Brute force: image pixel (u, v) averages the sensor pixels of its b_x × b_y block
    after the ROI offset; for a pinhole its ray (x/z, y/z) is their rays' mean."""
    path = write_camera_log(tmp_path / "c.mcap", binning=binning, roi=roi)
    with LogReader(path) as r:
        cam = r.image_camera(DEPTH).camera
        _, img = next(r.decoded(DEPTH))
    assert (cam.width, cam.height) == (img.width, img.height)
    sensor = PinholeCamera(W, H, FX, FY, CX, CY)
    bx, by = max(binning[0], 1), max(binning[1], 1)
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    mean = np.zeros((cam.height, cam.width, 2))
    for i in range(bx):
        for j in range(by):
            mean += sensor.rays[roi[1] + by * v + j, roi[0] + bx * u + i]
    mean /= bx * by
    np.testing.assert_allclose(cam.rays, mean, rtol=0, atol=1e-12)


def test_a_distorted_binned_camera_keeps_d_and_projects_as_the_sensor(tmp_path) -> None:
    d = (-0.2, 0.05, 0.001, -0.0005, 0.0)
    path = write_camera_log(tmp_path / "c.mcap", d=d, binning=(2, 2), roi=(8, 4, 40, 48, False))
    with LogReader(path) as r:
        cam = r.image_camera(DEPTH).camera
    assert isinstance(cam, DistortedCamera) and cam.d == d
    sensor = DistortedCamera(W, H, FX, FY, CX, CY, "plumb_bob", d)
    rng = np.random.default_rng(0)
    p = np.column_stack([rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.2, 0.2, 50),
                         np.ones(50)])
    us = sensor.project(p)  # sensor pixel coordinates
    expect = (us - [8 + 0.5, 4 + 0.5]) / 2.0  # block centre at 2 u + 0.5 + offset
    np.testing.assert_allclose(cam.project(p), expect, rtol=0, atol=1e-9)


@pytest.mark.parametrize("roi", [(40, 0, 10, 30, False), (0, 0, 49, 64, False),
                                 (0, 0, 10, 0, False)])
def test_an_roi_beyond_the_sensor_is_refused_naming_the_topic(tmp_path, roi) -> None:
    path = write_camera_log(tmp_path / "c.mcap", roi=roi, image_size=(8, 8))
    with LogReader(path) as r, pytest.raises(LogTopicError) as e:
        r.camera_info(INFO)
    msg = str(e.value)
    assert "\n" not in msg and INFO in msg and "roi" in msg
