"""Small derived calibration logs for the tests, written with LogWriter from the
fixture ``fixtures/calibration.mcap`` (a subset of its messages, topics dropped,
images edited or swapped, joint stamps shifted)."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import numpy as np

from hri_tools.calibration import sphere_image
from hri_tools.geometry.transforms import invert
from hri_tools.logs import LogReader, LogWriter
from hri_tools.logs import schemas as sch
from hri_tools.logs.images import camera_model, image_array
from hri_tools.robot import load_robot

FIXTURE = Path(__file__).resolve().parents[2] / "fixtures" / "calibration.mcap"

#: the topics a calibration run reads (labels and /tf are left out: not needed)
TOPICS = (sch.RGB_TOPIC, sch.RGB_INFO_TOPIC, sch.DEPTH_TOPIC, sch.DEPTH_INFO_TOPIC,
          sch.JOINT_STATES_TOPIC, sch.TF_STATIC_TOPIC, sch.GT_RGB_CAMERA_POSE_TOPIC,
          sch.GT_CAMERA_POSE_TOPIC)
IMAGES = (sch.RGB_TOPIC, sch.DEPTH_TOPIC)


@functools.lru_cache(maxsize=4)
def _stamps(src: Path) -> tuple[int, ...]:
    with LogReader(src) as r:
        return tuple(f.stamp_ns for f in r.images(sch.RGB_TOPIC))


def image_stamps(src: Path = FIXTURE) -> np.ndarray:
    """Header stamps (ns) of the RGB frames of ``src`` (read once per file)."""
    return np.array(_stamps(Path(src)), dtype=np.int64)


def derive(dst: Path, *, src: Path = FIXTURE, drop: Iterable[str] = (),
           keep_image: Callable[[str, int], bool] | None = None,
           edit_rgb: Callable[[int, np.ndarray], np.ndarray] | None = None,
           swap: Mapping[int, int] | None = None,
           joint_shift_ns: int = 0,
           extra: Callable[[LogWriter], None] | None = None) -> Path:
    """Copy the calibration topics of ``src`` into ``dst``, changed as asked.

    ``keep_image(topic, stamp)`` filters RGB and depth images; ``edit_rgb(stamp,
    rgb)`` returns a new RGB image; ``swap`` {stamp: other stamp} writes the RGB
    and depth content of the other frame under this stamp (a wrong detection: the
    target as seen at another pose); ``joint_shift_ns`` shifts the joint-state
    stamps; ``extra(writer)`` writes more messages at the end.
    """
    dropped = set(drop)
    topics = [t for t in TOPICS if t not in dropped]
    swap = dict(swap or {})
    with LogReader(src) as r:
        stash: dict[tuple[str, int], np.ndarray] = {}
        if swap:
            wanted = set(swap.values())
            for topic in IMAGES:
                for f in r.images(topic):
                    if f.stamp_ns in wanted:
                        stash[(topic, f.stamp_ns)] = np.array(f.array)
        present = [t for t in topics if t in r.topics]
        with LogWriter(dst, dict(r.hri_metadata)) as w:
            for info, m in r.messages(present):
                msg = r.decode(info, m)
                t = info.topic
                if t in IMAGES:
                    if keep_image is not None and not keep_image(t, msg.stamp_ns):
                        continue
                    arr = image_array(msg, t)
                    if msg.stamp_ns in swap:
                        arr = stash[(t, swap[msg.stamp_ns])]
                    if t == sch.RGB_TOPIC:
                        if edit_rgb is not None:
                            arr = edit_rgb(msg.stamp_ns, np.array(arr))
                        w.write_rgb(msg.stamp_ns, np.ascontiguousarray(arr), msg.frame_id,
                                    log_time_ns=m.log_time)
                    else:
                        w.write_depth(msg.stamp_ns, np.ascontiguousarray(arr), msg.frame_id,
                                      log_time_ns=m.log_time)
                elif t in (sch.RGB_INFO_TOPIC, sch.DEPTH_INFO_TOPIC):
                    cam = camera_model(msg, t)
                    w.write_camera_info(msg.stamp_ns, cam.camera, msg.frame_id, t,
                                        log_time_ns=m.log_time)
                elif t == sch.JOINT_STATES_TOPIC:
                    vel = msg.velocity if msg.velocity.size else None
                    w.write_joint_state(msg.stamp_ns + joint_shift_ns, msg.names, msg.position,
                                        vel, log_time_ns=m.log_time + joint_shift_ns)
                elif t == sch.TF_STATIC_TOPIC:
                    w.write_tf(msg[0].stamp_ns, [(tr.parent, tr.child, tr.T) for tr in msg],
                               static=True, log_time_ns=m.log_time)
                else:
                    stamp, frame, T = msg
                    w.write_pose(t, stamp, frame, T, log_time_ns=m.log_time)
            if extra is not None:
                extra(w)
    return dst


def detections_log(tmp_path: Path, wrong_fraction: float = 0.0, seed: int = 3
                   ) -> tuple[Path, int, int, np.ndarray]:
    """A log with /calibration/target detections instead of images: at joint sample
    stamps, the true centre (FK through the true T_bc) plus 2 mm noise, every third in
    the depth frame; some invalid; ``wrong_fraction`` replaced by random positions."""
    with LogReader(FIXTURE) as r:
        T_bc = r.poses(sch.GT_RGB_CAMERA_POSE_TOPIC).poses[0]
        cam = r.image_camera(sch.RGB_TOPIC).camera
        traj = r.joint_states()
        T_cd = r.tf_static()[(sch.RGB_FRAME, sch.DEPTH_FRAME)]
    robot = load_robot()
    rng = np.random.default_rng(seed)
    cols = [traj.names.index(n) for n in robot.joint_names]
    idx = np.arange(0, len(traj), 3)
    wrong = rng.random(len(idx)) < wrong_fraction
    invalid = np.zeros(len(idx), dtype=bool)
    invalid[5::17] = True

    def extra(w: LogWriter) -> None:
        for k, i in enumerate(idx):
            stamp = int(traj.stamps_ns[i])
            if invalid[k]:
                w.write_target_observation(stamp, valid=False, reason="occluded")
                continue
            pb = robot.link_poses(traj.position[i, cols])["arm_left_target"][:3, 3]
            pc = invert(T_bc)[:3, :3] @ pb + invert(T_bc)[:3, 3] + rng.normal(0, 0.002, 3)
            if wrong[k]:
                pc = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.4, 0.4),
                               rng.uniform(1.0, 2.2)])
            uv, area = sphere_image(cam, pc, 0.04)
            if k % 7 == 1:
                area[0] = 0.0  # a position without an area (a 3-D detector)
            frame, pos = sch.RGB_FRAME, pc
            if k % 3 == 0:
                frame, pos = sch.DEPTH_FRAME, invert(T_cd)[:3, :3] @ pc + invert(T_cd)[:3, 3]
            w.write_target_observation(stamp, uv[0, 0], uv[0, 1], float(area[0]),
                                       position=pos, frame_id=frame)

    path = derive(tmp_path / "det.mcap", drop=(sch.RGB_TOPIC, sch.DEPTH_TOPIC), extra=extra)
    return path, int(invalid.sum()), int((wrong & ~invalid).sum()), T_bc
