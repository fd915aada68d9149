"""Image messages as numpy views, and camera models from CameraInfo."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.logs.cdr_decode import CameraInfoMsg, ImageMsg
from hri_tools.logs.errors import LogFormatError, LogTopicError
from hri_tools.logs.schemas import IMAGE_ENCODINGS

DEPTH_ENCODINGS = ("16UC1", "mono16")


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


def depth_array(msg: ImageMsg, topic: str) -> np.ndarray:
    """The (H, W) uint16 millimetre view of a depth image; other encodings are refused."""
    if msg.encoding not in DEPTH_ENCODINGS:
        if msg.encoding in IMAGE_ENCODINGS:
            raise LogTopicError(f"{topic}: depth encoding {msg.encoding!r} is not 16UC1 "
                                "millimetres (convert the bag with `hri convert`)")
        raise LogTopicError(f"{topic}: unknown depth encoding {msg.encoding!r} "
                            "(expected 16UC1 millimetres)")
    if msg.is_bigendian:
        raise LogTopicError(f"{topic}: big-endian depth image (expected little-endian 16UC1 "
                            "millimetres)")
    return image_array(msg, topic)


@dataclass(frozen=True)
class CameraModel:
    """A camera as its CameraInfo describes it: pinhole intrinsics, distortion, frame."""

    topic: str
    frame_id: str
    camera: PinholeCamera
    distortion_model: str
    d: np.ndarray
    K: np.ndarray
    P: np.ndarray
    stamp_ns: int


def camera_model(msg: CameraInfoMsg, topic: str) -> CameraModel:
    """The pinhole model (4.1) of a CameraInfo: f s_x = K[0,0], f s_y = K[1,1], c = K[:2, 2]."""
    K = msg.K
    if msg.width == 0 or msg.height == 0 or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise LogTopicError(f"{topic}: CameraInfo without a usable size or focal length "
                            f"({msg.width}x{msg.height}, fx={K[0, 0]}, fy={K[1, 1]})")
    cam = PinholeCamera(int(msg.width), int(msg.height), float(K[0, 0]), float(K[1, 1]),
                        float(K[0, 2]), float(K[1, 2]))
    return CameraModel(topic, msg.frame_id, cam, msg.distortion_model, msg.d, K, msg.P,
                       msg.stamp_ns)
