"""Per-frame steps of calibrating from a log: detections (from RGB frames or a
detections topic), joint states at each image stamp, and depth-image fixes.

Every frame ends up either *usable* or rejected with one reason (counted):
the detector's :data:`~hri_tools.calibration.detection.REASONS`, a logged
detection's own reason, ``no_joint_state`` (no joint sample within the
tolerance on both sides of the image stamp: never extrapolated, never a far
sample), and for the depth model ``no_depth_frame`` (no depth image within the
sync tolerance of the RGB stamp) or the depth fit's reasons (``no_depth``,
``outside_depth_image``, ``depth_mismatch``, ...); a logged detection without an
area (a position only) is ``no_area`` for the area and depth models.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hri_tools.calibration.depth_models import target_from_area_exact, target_from_depth
from hri_tools.calibration.detection import DetectorParams, detect_target
from hri_tools.calibration.errors import DetectionError, ObservationError
from hri_tools.calibration.kinematics import moving_joints
from hri_tools.frames.joints import columns
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.logs import LogReader
from hri_tools.logs.images import depth_array
from hri_tools.logs.interpolate import JointTrajectory
from hri_tools.robot.model import RobotModel
from hri_tools.sensing.cloud import depth_scale as metres_per_unit

Array = NDArray[np.float64]
Progress = Callable[[int, int], None]

NO_JOINT_STATE = "no_joint_state"
NO_DEPTH_FRAME = "no_depth_frame"
NO_AREA = "no_area"
INVALID = "invalid"
RGB_ENCODINGS = ("rgb8", "bgr8")


@dataclass
class FrameTable:
    """One row per frame: stamp (ns), detection (u, v, area) px, optional logged position
    (header frame), and the rejection reason ("" while usable)."""

    stamps_ns: NDArray[np.int64]
    uva: Array
    reasons: list[str]
    positions: Array | None = None
    position_frames: tuple[str, ...] = ()

    def __len__(self) -> int:
        return len(self.stamps_ns)

    @property
    def usable(self) -> NDArray[np.bool_]:
        """Frames not rejected so far."""
        return np.array([not r for r in self.reasons], dtype=bool)

    def reject(self, mask: NDArray[np.bool_], reason: str) -> None:
        """Reject the still-usable frames selected by ``mask``."""
        for i in np.nonzero(mask)[0]:
            if not self.reasons[i]:
                self.reasons[i] = reason

    def counts(self) -> dict[str, int]:
        """Rejections per reason, most frequent first (ties by name)."""
        c: dict[str, int] = {}
        for r in self.reasons:
            if r:
                c[r] = c.get(r, 0) + 1
        return dict(sorted(c.items(), key=lambda kv: (-kv[1], kv[0])))


def _rgb(array: np.ndarray, encoding: str, where: str) -> np.ndarray:
    if encoding == "rgb8":
        return array
    if encoding == "bgr8":
        return array[..., ::-1]
    raise DetectionError(f"{where}: image encoding {encoding!r} is not "
                         f"{' or '.join(RGB_ENCODINGS)}")


def detect_in_images(reader: LogReader, topic: str, camera: PinholeCamera,
                     params: DetectorParams | None = None, progress: Progress | None = None,
                     total: int = 0) -> FrameTable:
    """Run :func:`detect_target` on every image of ``topic`` (sizes checked against the
    camera model)."""
    where = f"{reader.path}: {topic}"
    stamps: list[int] = []
    uva: list[tuple[float, float, float]] = []
    reasons: list[str] = []
    for k, f in enumerate(reader.images(topic)):
        img = _rgb(f.array, f.encoding, where)
        if img.shape[:2] != (camera.height, camera.width):
            raise DetectionError(f"{where}: image at stamp {f.stamp_ns} ns is "
                                 f"{img.shape[1]}x{img.shape[0]}, its camera_info says "
                                 f"{camera.width}x{camera.height}")
        d = detect_target(img, params)
        stamps.append(f.stamp_ns)
        uva.append((d.u, d.v, d.area))
        reasons.append(d.reason or "")
        if progress is not None:
            progress(k + 1, total)
    return FrameTable(np.array(stamps, dtype=np.int64), np.array(uva, dtype=float).reshape(-1, 3),
                      reasons)


def detections_from_topic(reader: LogReader, topic: str) -> FrameTable:
    """The logged ``TargetObservation`` messages of ``topic`` as a frame table."""
    msgs = reader.target_observations(topic)
    stamps = np.array([m.stamp_ns for m in msgs], dtype=np.int64)
    uva = np.array([(m.u, m.v, m.area) for m in msgs], dtype=float).reshape(-1, 3)
    reasons = []
    for m in msgs:
        if not m.valid:
            reasons.append(m.reason.strip() or INVALID)
        elif not np.all(np.isfinite([m.u, m.v, m.area])):
            reasons.append(INVALID)
        else:
            reasons.append("")
    have = [m.position is not None for m in msgs]
    positions = None
    frames: tuple[str, ...] = ()
    if any(have):
        positions = np.array([m.position if m.position is not None else np.full(3, np.nan)
                              for m in msgs], dtype=float)
        frames = tuple(m.frame_id for m in msgs)
    return FrameTable(stamps, uva, reasons, positions, frames)


def joints_at_stamps(traj: JointTrajectory, robot: RobotModel, link: str,
                     stamps_ns: NDArray[np.int64], tolerance_ns: int, where: str
                     ) -> tuple[Array, NDArray[np.bool_]]:
    """Robot configurations (N, n) at the stamps, linearly interpolated in joint space
    (:meth:`JointTrajectory.at_many`), and which stamps were matched. Joints that do
    not move ``link`` and are absent from the log are 0 (they do not change p_b)."""
    cols = columns(traj.names, robot, required=moving_joints(robot, link),
                   why=f"to move {link}", topic=where)
    pos, ok = traj.at_many(stamps_ns, tolerance_ns)
    q = np.zeros((len(stamps_ns), robot.n))
    have = cols >= 0
    q[:, have] = pos[:, cols[have]]
    q[~ok] = np.nan
    return q, ok


def depth_fixes(reader: LogReader, topic: str, depth_camera: PinholeCamera,
                rgb_camera: PinholeCamera, T_cd: Array, table: FrameTable, radius: float,
                sync_ns: int, axial_sigma: tuple[float, float],
                progress: Progress | None = None, done: int = 0, total: int = 0,
                depth_scale: float | None = None) -> tuple[Array, Array]:
    """Depth-image target centres (RGB frame) and range σ for the usable frames, each
    from the depth image nearest its stamp within ``sync_ns``
    (:func:`target_from_depth`). Depth is read as the filter reads it
    (:func:`hri_tools.logs.images.depth_array`: 16UC1 × ``depth_scale`` m per unit,
    None = mm; 32FC1 in m, no reading where not > 0; a scale on 32FC1 refused). Rejects
    frames without one or whose fit fails."""
    where = f"{reader.path}: {topic}"
    idx = np.nonzero(table.usable)[0]
    order = idx[np.argsort(table.stamps_ns[idx], kind="stable")]
    t_sorted = table.stamps_ns[order]
    best = np.full(len(table), np.iinfo(np.int64).max, dtype=np.int64)
    p_cam = np.full((len(table), 3), np.nan)
    sigma = np.full(len(table), np.nan)
    fail: dict[int, str] = {}
    # the area model's centres, each the fit's start, for every usable frame at once
    guess = np.full((len(table), 3), np.nan)
    if len(idx):
        guess[idx] = target_from_area_exact(rgb_camera, table.uva[idx, 0], table.uva[idx, 1],
                                            table.uva[idx, 2], radius)
    for k, (_, f) in enumerate(reader.decoded(topic)):
        if progress is not None:
            progress(done + k + 1, total)
        lo = np.searchsorted(t_sorted, f.stamp_ns - sync_ns, side="left")
        hi = np.searchsorted(t_sorted, f.stamp_ns + sync_ns, side="right")
        if lo == hi:
            continue
        if (f.height, f.width) != (depth_camera.height, depth_camera.width):
            raise ObservationError(f"{where}: depth image at stamp {f.stamp_ns} ns is "
                                   f"{f.width}x{f.height}, its camera_info "
                                   f"says {depth_camera.width}x{depth_camera.height}")
        depth_m = None
        for i in order[lo:hi]:
            dt = abs(int(table.stamps_ns[i]) - int(f.stamp_ns))
            if dt >= best[i]:
                continue
            if depth_m is None:  # the filter's depth reader, then metres
                d = depth_array(f, where, depth_scale=depth_scale)
                depth_m = d.astype(float) * metres_per_unit(d, where)
            u, v, a = table.uva[i]
            fix = target_from_depth(depth_m, depth_camera, rgb_camera, T_cd, u, v, a, radius,
                                    axial_sigma=axial_sigma, area_guess=guess[i])
            best[i] = dt
            if fix.ok:
                p_cam[i], sigma[i] = fix.p_cam, fix.range_sigma
                fail.pop(int(i), None)
            else:
                p_cam[i], sigma[i] = np.nan, np.nan
                fail[int(i)] = fix.reason or "depth_failed"
    no_frame = np.zeros(len(table), dtype=bool)
    no_frame[idx[best[idx] == np.iinfo(np.int64).max]] = True
    table.reject(no_frame, NO_DEPTH_FRAME)
    for i, reason in sorted(fail.items()):
        mask = np.zeros(len(table), dtype=bool)
        mask[i] = True
        table.reject(mask, reason)
    return p_cam, sigma
