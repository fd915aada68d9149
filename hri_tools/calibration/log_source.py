"""Calibration observations from an hri log (§4.1): the target detected in RGB frames
(or logged ``/calibration/target`` detections), joint states interpolated to each
image stamp, p_b = k(θ) by FK of the target link, and the camera-frame centre by
the depth image or the area model (4.4)-(4.5).

T_cd comes from the log's ``/tf_static`` (RGB → depth optical frame) when it is
there, else from the configuration (``sensor.t_cd``); the ground truth, when
logged, from ``/ground_truth/rgb_camera_pose`` (T_bc) or
``/ground_truth/camera_pose`` (T_bd, so T_bc = T_bd T_cd⁻¹). Each is reported
with its source: nothing is assumed silently.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hri_tools.calibration import depth_models, noise
from hri_tools.calibration.depth_models import AreaReference
from hri_tools.calibration.detection import DetectorParams
from hri_tools.calibration.errors import (
    CalibrationError,
    DegenerateGeometryError,
    DetectionError,
    ObservationError,
)
from hri_tools.calibration.extrinsics import t_cd_from_offset
from hri_tools.calibration.kinematics import target_positions_q
from hri_tools.calibration.log_frames import (
    NO_AREA,
    NO_JOINT_STATE,
    FrameTable,
    Progress,
    depth_fixes,
    detect_in_images,
    detections_from_topic,
    joints_at_stamps,
)
from hri_tools.calibration.observations import Observations
from hri_tools.frames.extrinsics import static_pose
from hri_tools.frames.topics import topics_of_type
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.distortion import lens_note
from hri_tools.geometry.transforms import invert
from hri_tools.logs import DEFAULT_TOLERANCE_NS, LogReader
from hri_tools.logs import schemas as sch
from hri_tools.robot.model import RobotModel

Array = NDArray[np.float64]

DEPTH_FROM = ("depth", "area")
MIN_USABLE = 3


@dataclass(frozen=True)
class LogOptions:
    """Where to look in the log and how to turn detections into positions.

    ``depth_from``: ``depth`` (depth image), ``area`` (area model ``area_model``:
    ``exact`` or ``printed`` (4.4) with ``reference``), or None: depth when a depth
    image is logged (for logged detections: their positions when all valid ones carry
    one). ``rgb_camera`` and ``t_cd`` are used only when the log has no RGB
    camera_info / no T_cd in /tf_static. ``rgb_info_topic`` / ``depth_info_topic`` "":
    the image topic's camera_info sibling; ``depth_scale``: m per 16UC1 unit (None: mm).
    """

    rgb_topic: str = sch.RGB_TOPIC
    depth_topic: str = sch.DEPTH_TOPIC
    joints_topic: str = sch.JOINT_STATES_TOPIC
    rgb_info_topic: str = ""
    depth_info_topic: str = ""
    depth_scale: float | None = None
    target_topic: str = sch.TARGET_TOPIC
    use_detections: bool = False
    depth_from: str | None = None
    area_model: str = "exact"
    reference: AreaReference | None = None
    tolerance_ns: int = DEFAULT_TOLERANCE_NS
    depth_sync_ns: int = DEFAULT_TOLERANCE_NS
    target_link: str = "arm_left_target"
    radius: float = 0.04
    t_cd: tuple[float, float, float] = (0.025, 0.0, 0.0)
    rgb_camera: PinholeCamera | None = None
    noise: noise.NoiseModel = field(default_factory=noise.NoiseModel)
    detector: DetectorParams = field(default_factory=DetectorParams)


@dataclass(frozen=True)
class Truth:
    """The log's true T_bc, the topic it came from, and how far the logged camera pose
    moves over the log (mm; 0 for a fixed camera)."""

    T_bc: Array
    source: str
    spread_mm: float


@dataclass(frozen=True)
class LogObservations:
    """What a log gave: the usable ``observations`` (positions by ``depth_from``),
    the frame count and rejections per reason, the detections (u, v, area) of the
    usable frames, the cameras, T_cd and the ground truth, each with its source;
    ``lens_note``: when the depth image was read and some of its camera's pixels have
    no undistorted ray (read as no reading), the one-line note of
    :func:`hri_tools.geometry.lens_note` (else None)."""

    observations: Observations
    kind: str
    topic: str
    depth_from: str
    area_model: str
    frames: int
    rejections: dict[str, int]
    detections: Array
    rgb_camera: PinholeCamera
    rgb_camera_source: str
    T_cd: Array
    t_cd_source: str
    truth: Truth | None
    noise_model: noise.NoiseModel
    radius: float
    reference: AreaReference | None = None
    warnings: tuple[str, ...] = ()
    lens_note: str | None = None

    @property
    def usable(self) -> int:
        """Observations that reached the solver."""
        return len(self.observations)

    @property
    def has_areas(self) -> bool:
        """True when every usable frame has a detection area (the area models apply)."""
        return bool(np.all(self.detections[:, 2] > 0))

    def area_observations(self, area_model: str | None = None) -> Observations:
        """The same frames with positions by the area model (``exact`` or ``printed``)."""
        return area_positions(self.observations.p_base, self.detections, self.rgb_camera,
                              self.radius, area_model or self.area_model, self.reference,
                              self.noise_model, self.observations)


def area_positions(p_base: Array, uva: Array, camera: PinholeCamera, radius: float,
                   area_model: str, reference: AreaReference | None, nm: noise.NoiseModel,
                   like: Observations) -> Observations:
    """Observations with p_c from (u, v, area) by the exact silhouette or (4.4)-(4.5)."""
    u, v, a = uva[:, 0], uva[:, 1], uva[:, 2]
    if area_model == "exact":
        p_cam = depth_models.target_from_area_exact(camera, u, v, a, radius)
    elif area_model == "printed":
        ref = reference or depth_models.reference_from_radius(camera, radius)
        p_cam = depth_models.target_from_area(camera, u, v, a, ref)
    else:
        raise ObservationError(f"area model {area_model!r}: expected exact or printed")
    cov = noise.area_covariance(camera, p_cam, a, nm)
    return Observations(p_base, p_cam, cov, like.stamps, like.labels, like.source, uva)


def _t_cd(r: LogReader, opt: LogOptions, rgb_frame: str) -> tuple[Array, str]:
    """T_cd (depth optical frame in the RGB one) composed over /tf_static, between the
    cameras' frame_ids (their CameraInfo headers; the hri names when empty)."""
    info = opt.depth_info_topic or sch.camera_info_topic(opt.depth_topic)
    depth_frame = (r.camera_info(info).frame_id if info in r.topics else "") or sch.DEPTH_FRAME
    T = static_pose(r, rgb_frame or sch.RGB_FRAME, depth_frame)
    if T is not None:
        return np.asarray(T, dtype=float), sch.TF_STATIC_TOPIC
    return t_cd_from_offset(opt.t_cd), "config sensor.t_cd"


def _truth(r: LogReader, T_cd: Array, warnings: list[str]) -> Truth | None:
    for topic, to_bc in ((sch.GT_RGB_CAMERA_POSE_TOPIC, np.eye(4)),
                         (sch.GT_CAMERA_POSE_TOPIC, invert(T_cd))):
        if topic not in r.topics:
            continue
        ps = r.poses(topic)
        if len(ps.poses) == 0:
            continue
        if ps.frame_id not in ("", sch.BASE_FRAME):
            warnings.append(f"{topic} is in frame {ps.frame_id!r}, not {sch.BASE_FRAME}: "
                            "not used as ground truth")
            continue
        spread = float(1000.0 * np.max(np.linalg.norm(ps.poses[:, :3, 3] - ps.poses[0, :3, 3],
                                                      axis=1)))
        if spread > 1.0:
            warnings.append(f"{topic}: the camera moves by {spread:.1f} mm during the log; "
                            "compared with its first pose")
        name = topic if topic == sch.GT_RGB_CAMERA_POSE_TOPIC else f"{topic} · T_cd⁻¹"
        return Truth(ps.poses[0] @ to_bc, name, spread)
    return None


def _span(stamps: NDArray[np.int64]) -> str:
    if len(stamps) == 0:
        return "none"
    return f"{stamps.min() / 1e9:.3f}-{stamps.max() / 1e9:.3f} s"


def _kind(r: LogReader, opt: LogOptions) -> tuple[str, str]:
    has_rgb = opt.rgb_topic in r.topics
    has_det = opt.target_topic in r.topics
    if opt.use_detections:
        if not has_det:
            raise DetectionError(f"{r.path}: no detections topic {opt.target_topic}")
        return "detections", opt.target_topic
    if has_rgb:
        return "images", opt.rgb_topic
    if has_det:
        return "detections", opt.target_topic
    images = ", ".join(topics_of_type(r, sch.IMAGE)) or "none"
    raise DetectionError(f"{r.path}: no RGB topic {opt.rgb_topic} (and no {opt.target_topic} "
                         f"detections) to calibrate from (image topics in the log: {images}; "
                         "choose one with --rgb-topic)")


def _rgb_camera(r: LogReader, kind: str, opt: LogOptions) -> tuple[PinholeCamera, str, str]:
    """The RGB camera, where it came from, and its frame_id ("" when not logged)."""
    info = opt.rgb_info_topic or sch.camera_info_topic(opt.rgb_topic)
    if kind == "images" or info in r.topics:
        cm = r.camera_info(info)
        return cm.camera, info, cm.frame_id
    if opt.rgb_camera is None:
        raise ObservationError(f"{r.path}: no {info} and no RGB intrinsics given")
    return opt.rgb_camera, "config sensor.rgb", ""


def _depth_from(r: LogReader, kind: str, table: FrameTable, opt: LogOptions) -> str:
    has_depth = opt.depth_topic in r.topics
    if opt.depth_from is not None:
        if opt.depth_from not in DEPTH_FROM:
            raise CalibrationError(f"depth from {opt.depth_from!r}: expected depth or area")
        if opt.depth_from == "depth" and not has_depth:
            raise ObservationError(f"{r.path}: depth from the depth image needs "
                                   f"{opt.depth_topic}, which is not in the log")
        return opt.depth_from
    if kind == "detections" and table.positions is not None:
        valid = table.usable
        if np.all(np.isfinite(table.positions[valid])):
            return "position"
    return "depth" if has_depth else "area"


def _logged_positions(r: LogReader, table: FrameTable, T_cd: Array) -> Array:
    assert table.positions is not None
    out = np.full_like(table.positions, np.nan)
    for i, frame in enumerate(table.position_frames):
        p = table.positions[i]
        if frame in ("", sch.RGB_FRAME):
            out[i] = p
        elif frame == sch.DEPTH_FRAME:
            out[i] = T_cd[:3, :3] @ p + T_cd[:3, 3]
        else:
            raise ObservationError(f"{r.path}: detection at stamp {table.stamps_ns[i]} ns is in "
                                   f"frame {frame!r}; expected {sch.RGB_FRAME} or "
                                   f"{sch.DEPTH_FRAME}")
    return out


def _too_few(path: Path, table: FrameTable, what: str) -> DegenerateGeometryError:
    n = int(table.usable.sum())
    rej = ", ".join(f"{k}: {v}" for k, v in table.counts().items()) or "none"
    return DegenerateGeometryError(f"{path}: {n} usable observation(s) of {len(table)} "
                                   f"{what} (rejected: {rej}); at least {MIN_USABLE} "
                                   "non-collinear are needed")


def observations_from_log(path: str | Path, robot: RobotModel, options: LogOptions | None = None,
                          progress: Progress | None = None) -> LogObservations:
    """Read a calibration log into observations (module docstring); ``progress(done,
    total)`` is called per image read.

    Raises (all :class:`CalibrationError`, one line naming the log): no RGB topic
    (nor detections), the target never detected, no joint state at any image stamp
    where it was detected, fewer than 3 usable observations.
    """
    opt = options or LogOptions()
    p = Path(path)
    warnings: list[str] = []
    lens: str | None = None
    with LogReader(p) as r:
        kind, topic = _kind(r, opt)
        what = "RGB frames" if kind == "images" else "logged detections"
        camera, camera_source, rgb_frame = _rgb_camera(r, kind, opt)
        T_cd, t_cd_source = _t_cd(r, opt, rgb_frame)
        truth = _truth(r, T_cd, warnings)
        traj = r.joint_states(opt.joints_topic)
        n_rgb = r.topics[topic].count
        depth_count = r.topics[opt.depth_topic].count if opt.depth_topic in r.topics else 0
        will_depth = opt.depth_from == "depth" or (opt.depth_from is None and kind == "images"
                                                   and depth_count > 0)
        total = n_rgb + (depth_count if will_depth else 0)
        if kind == "images":
            table = detect_in_images(r, topic, camera, opt.detector, progress, total)
        else:
            table = detections_from_topic(r, topic)
        if len(table) == 0:
            raise DetectionError(f"{p}: {topic} has no messages")
        if not table.usable.any():
            rej = ", ".join(f"{k}: {v}" for k, v in table.counts().items())
            raise DetectionError(f"{p}: the target was never detected in the {len(table)} "
                                 f"{what} of {topic} ({rej})")
        detected = table.usable
        q, ok = joints_at_stamps(traj, robot, opt.target_link, table.stamps_ns,
                                 opt.tolerance_ns, f"{p}: {opt.joints_topic}")
        if not np.any(ok & detected):
            raise ObservationError(
                f"{p}: no joint state on {opt.joints_topic} within "
                f"{opt.tolerance_ns / 1e6:g} ms of any of the {int(detected.sum())} image stamps "
                f"where the target was detected (joint states: {_span(traj.stamps_ns)}, "
                f"images: {_span(table.stamps_ns[detected])})")
        table.reject(~ok, NO_JOINT_STATE)
        depth_from = _depth_from(r, kind, table, opt)
        if depth_from != "position":
            table.reject(~(table.uva[:, 2] > 0), NO_AREA)
        p_cam = np.full((len(table), 3), np.nan)
        sigma = np.full(len(table), np.nan)
        if depth_from == "depth":
            dcam = r.camera_info(opt.depth_info_topic
                                 or sch.camera_info_topic(opt.depth_topic)).camera
            lens = lens_note(dcam, opt.depth_topic)
            nm = opt.noise
            done = n_rgb if kind == "images" else 0
            p_cam, sigma = depth_fixes(r, opt.depth_topic, dcam, camera, T_cd, table,
                                       opt.radius, opt.depth_sync_ns, (nm.depth_a, nm.depth_b),
                                       progress, done, done + depth_count,
                                       depth_scale=opt.depth_scale)
        elif depth_from == "position":
            p_cam = _logged_positions(r, table, T_cd)
    use = table.usable
    if use.sum() < MIN_USABLE:
        raise _too_few(p, table, what)
    idx = np.nonzero(use)[0]
    p_base = target_positions_q(robot, q[idx], opt.target_link)
    stamps = table.stamps_ns[idx] / 1e9
    labels = tuple(f"{t:.3f}s" for t in stamps)
    uva = table.uva[idx]
    base = Observations(p_base, np.zeros_like(p_base), None, stamps, labels, str(p), uva)
    if depth_from == "area":
        obs = area_positions(p_base, uva, camera, opt.radius, opt.area_model, opt.reference,
                             opt.noise, base)
    else:
        pc = p_cam[idx]
        cov: Array
        if depth_from == "depth":
            cov = noise.depth_covariance(camera, pc, sigma[idx], opt.noise)
        else:
            cov = noise.default_covariance(camera, pc, opt.noise)
        obs = Observations(p_base, pc, cov, stamps, labels, str(p), uva)
    return LogObservations(obs, kind, topic, depth_from, opt.area_model, len(table),
                           table.counts(), uva, camera, camera_source, T_cd, t_cd_source,
                           truth, opt.noise, opt.radius, opt.reference, tuple(warnings),
                           lens)
