"""Image messages as numpy views, and camera models from CameraInfo."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.distortion import MODELS, DistortionError, camera_with_distortion
from hri_tools.logs.cdr_decode import FULL_IMAGE, CameraInfoMsg, ImageMsg, RegionOfInterest
from hri_tools.logs.errors import LogFormatError, LogTopicError
from hri_tools.logs.schemas import IMAGE_ENCODINGS

DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
#: distortion models ROS drivers publish that are not read, and why
UNSUPPORTED = {"equidistant": "the fisheye model", "fisheye": "the fisheye model"}
MM = 0.001  # m per unit of a 16UC1 image in millimetres


def image_array(msg: ImageMsg, topic: str) -> np.ndarray:
    """A read-only (H, W) or (H, W, C) view of the image data (no copy)."""
    spec = IMAGE_ENCODINGS.get(msg.encoding)
    if spec is None:
        raise LogTopicError(f"{topic}: unknown image encoding {msg.encoding!r} "
                            f"(known: {', '.join(IMAGE_ENCODINGS)})")
    dtype = np.dtype(spec[0])
    if msg.is_bigendian and dtype.itemsize > 1:
        dtype = dtype.newbyteorder(">")
    channels = spec[1]
    h, w = msg.height, msg.width
    row = w * channels * dtype.itemsize
    if msg.step < row or msg.data.nbytes < msg.step * h:
        raise LogFormatError(f"{topic}: image at stamp {msg.stamp_ns} ns has {msg.data.nbytes} "
                             f"bytes for {h}x{w} {msg.encoding} with step {msg.step}")
    shape: tuple[int, ...] = (h, w) if channels == 1 else (h, w, channels)
    if msg.step == row:
        a = np.frombuffer(msg.data, dtype=dtype, count=h * w * channels)
        return a.reshape(shape)
    strides: tuple[int, ...] = (msg.step, dtype.itemsize) if channels == 1 else \
        (msg.step, channels * dtype.itemsize, dtype.itemsize)
    a = np.ndarray(shape, dtype=dtype, buffer=msg.data, strides=strides)
    a.flags.writeable = False
    return a


def depth_array(msg: ImageMsg, topic: str, *, depth_scale: float | None = None) -> np.ndarray:
    """The (H, W) depth of a depth image, read-only, in one of the two units the
    filter takes (:func:`hri_tools.sensing.cloud.depth_scale`):

    - ``16UC1``/``mono16`` with ``depth_scale`` None or 0.001 (m per unit): the uint16
      millimetre view of the message (no copy);
    - ``16UC1``/``mono16`` with another ``depth_scale`` (m per unit, e.g. 0.00025 for a
      RealSense L515): float32 metres, raw × scale (0 stays 0: no reading);
    - ``32FC1`` (metres, as ROS drivers publish it): float32 metres, the view itself
      when every value is a reading, else a copy where NaN, ±inf and values ≤ 0 (the
      ROS conventions for no reading) are 0, the no-reading value of the filter.
      ``depth_scale`` must then be None or 1.

    Big-endian images are byte-swapped into a native copy. Other encodings are refused.
    """
    if msg.encoding not in DEPTH_ENCODINGS:
        if msg.encoding in IMAGE_ENCODINGS:
            raise LogTopicError(f"{topic}: depth encoding {msg.encoding!r} is not 16UC1 "
                                "millimetres (nor mono16, nor 32FC1 metres)")
        raise LogTopicError(f"{topic}: unknown depth encoding {msg.encoding!r} "
                            f"(expected {', '.join(DEPTH_ENCODINGS)})")
    if depth_scale is not None and not (np.isfinite(depth_scale) and depth_scale > 0):
        raise LogTopicError(f"{topic}: depth scale {depth_scale!r} m per unit must be a "
                            "finite number > 0")
    a = image_array(msg, topic)
    if a.dtype.byteorder == ">":
        a = _read_only(a.astype(a.dtype.newbyteorder("=")))
    if a.dtype == np.float32:
        if depth_scale is not None and depth_scale != 1.0:
            raise LogTopicError(f"{topic}: 32FC1 depth is in metres; a depth scale of "
                                f"{depth_scale} m per unit does not apply to it")
        good = (a > 0) & (a < np.inf)
        return a if good.all() else _read_only(np.where(good, a, np.float32(0)))
    if depth_scale is None or depth_scale == MM:
        return a
    return _read_only(a.astype(np.float32) * np.float32(depth_scale))


def _read_only(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class CameraModel:
    """A camera as its CameraInfo describes it: the raw distortion model and D, K, P
    (as in the message: full resolution), binning, ROI and the frame. ``pinhole`` is
    K alone, carried to the image's pixels (binning and ROI applied); :attr:`camera`
    is the camera to read the image with (module :func:`camera_model`)."""

    topic: str
    frame_id: str
    pinhole: PinholeCamera
    distortion_model: str
    d: np.ndarray
    K: np.ndarray
    P: np.ndarray
    stamp_ns: int
    lens: PinholeCamera | None = None  # the camera with its distortion, None if refused
    refused: str = ""  # why the distortion cannot be read ("" when it can)
    binning: tuple[int, int] = (1, 1)  # binning_x, binning_y (0 in the message: 1)
    roi: RegionOfInterest = FULL_IMAGE  # px of the full-resolution sensor

    @property
    def camera(self) -> PinholeCamera:
        """A :class:`~hri_tools.geometry.camera.PinholeCamera` when D is all zero (or
        empty), a :class:`~hri_tools.geometry.distortion.DistortedCamera` for a known
        model with D ≠ 0; :class:`LogTopicError` (one line naming the topic) for a
        model that is not supported with D ≠ 0: nothing reads its pixels as a pinhole."""
        if self.lens is None:
            raise LogTopicError(self.refused)
        return self.lens


def camera_model(msg: CameraInfoMsg, topic: str) -> CameraModel:
    """The camera of a CameraInfo: the pinhole model (4.1) with f s_x = K[0,0],
    f s_y = K[1,1], c = K[:2, 2], and the ROS/OpenCV distortion (``plumb_bob``,
    ``rational_polynomial``; :mod:`hri_tools.geometry.distortion`) when D ≠ 0. K and D
    describe the raw image (ROS semantics); P, the rectified image's, is kept but not
    used. Binning and ROI carry K to the image's pixels (:func:`binned_pinhole`). A
    size or focal length that is not usable, a skewed K or an ROI beyond the sensor is
    refused here; another model with D ≠ 0 (e.g. ``equidistant``) or a D its model does not take
    when :attr:`CameraModel.camera` is asked for (``hri info`` still lists it)."""
    K = msg.K
    if msg.width == 0 or msg.height == 0 or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise LogTopicError(f"{topic}: CameraInfo without a usable size or focal length "
                            f"({msg.width}x{msg.height}, fx={K[0, 0]}, fy={K[1, 1]})")
    if K[0, 1] != 0:
        raise LogTopicError(f"{topic}: CameraInfo K has a skew K[0,1] = {K[0, 1]} (not "
                            "supported: only f s_x, f s_y, c_x, c_y are used)")
    pin = binned_pinhole(msg, topic)
    lens: PinholeCamera | None = None
    refused = ""
    try:
        lens = camera_with_distortion(pin, msg.distortion_model, msg.d)
    except DistortionError as exc:
        if exc.model in MODELS:
            what = f": {exc.detail}"
        else:
            what = " is not supported" + (f" ({UNSUPPORTED[exc.model]})"
                                          if exc.model in UNSUPPORTED else "")
        refused = (f"{topic}: CameraInfo distortion model {exc.model!r} with D = "
                   f"{np.asarray(msg.d).tolist()}{what}; known: {', '.join(MODELS)} "
                   "(or D all zero)")
    return CameraModel(topic, msg.frame_id, pin, msg.distortion_model, msg.d, K, msg.P,
                       msg.stamp_ns, lens, refused,
                       (max(msg.binning_x, 1), max(msg.binning_y, 1)), msg.roi)


def binned_pinhole(msg: CameraInfoMsg, topic: str) -> PinholeCamera:
    """K of a CameraInfo carried to the pixels of its image, as ROS defines binning and
    ROI: K is the full-resolution sensor's (``msg.width`` × ``msg.height``); the image
    is the ROI (all zero: the whole sensor) binned by (b_x, b_y) (0 or 1: none), so
    its pixel u holds the sensor pixels b_x u … b_x u + b_x − 1 after the ROI's x
    offset, centred at u_s = b_x u + (b_x − 1)/2 + x_offset. Hence f s_x' = f s_x / b_x,
    c_x' = (c_x − x_offset − (b_x − 1)/2) / b_x, the same for y, and a size of
    ⌊roi width / b_x⌋ × ⌊roi height / b_y⌋. D is unchanged (it acts on normalized
    coordinates). An ROI beyond the sensor is refused (one line naming the topic)."""
    K = msg.K
    bx, by = max(int(msg.binning_x), 1), max(int(msg.binning_y), 1)
    x0, y0, rh, rw, _ = msg.roi
    if rw == 0 and rh == 0 and x0 == 0 and y0 == 0:
        rw, rh = msg.width, msg.height
    if rw == 0 or rh == 0 or x0 + rw > msg.width or y0 + rh > msg.height \
            or rw < bx or rh < by:
        raise LogTopicError(f"{topic}: CameraInfo roi (x_offset {x0}, y_offset {y0}, "
                            f"width {msg.roi.width}, height {msg.roi.height}) with binning "
                            f"{bx}x{by} is not inside the {msg.width}x{msg.height} sensor")
    return PinholeCamera(rw // bx, rh // by, float(K[0, 0]) / bx, float(K[1, 1]) / by,
                         (float(K[0, 2]) - x0 - (bx - 1) / 2) / bx,
                         (float(K[1, 2]) - y0 - (by - 1) / 2) / by)
