"""Extrinsics sources: the ground-truth pose nearest within the tolerance, a fixed
matrix, T_cd composed over a RealSense /tf_static, and a /tf edge interpolated per
frame (frames skipped, with the reason, outside the edge's samples)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from driver_log import DriverLog, optical_rotation, write_driver_log
from scipy.spatial.transform import Rotation, Slerp

from hri_tools.frames import Extrinsics, FrameSource, Topics, file_extrinsics
from hri_tools.frames.extrinsics import static_pose
from hri_tools.logs import LogReader
from hri_tools.robot import load_robot


def test_ground_truth_nearest_within_tolerance() -> None:
    poses = np.stack([np.eye(4), np.eye(4)])
    poses[1, 0, 3] = 5.0
    ext = Extrinsics("ground_truth", "gt", stamps_ns=np.array([0, 100]), poses=poses,
                     tolerance_ns=20)
    assert ext.at(10).T[0, 3] == 0.0
    assert ext.at(95).T[0, 3] == 5.0
    far = ext.at(50)
    assert far.T is None and "within" in far.reason
    T = np.eye(4)
    T[2, 3] = 1.0
    assert file_extrinsics(T, "x.yaml").at(123).T[2, 3] == 1.0


def _pose(rot: Rotation, p: list[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rot.as_matrix()
    T[:3, 3] = p
    return T


def _small_log(path: Path, static: list, tf: list, n: int = 4) -> tuple[Path, list[int]]:
    model = load_robot()
    stamps = [1_000_000_000 + k * 50_000_000 for k in range(n)]
    depth = [(t, np.zeros((24, 32), np.uint16)) for t in stamps]
    js = list(range(stamps[0] - 50_000_000, stamps[-1] + 60_000_000, 10_000_000))
    q = np.zeros((len(js), model.n))
    write_driver_log(path, DriverLog(depth=depth, intrinsics=(32, 24, 30.0, 30.0, 15.5, 11.5),
                                     joint_names=model.joint_names, joint_stamps=js,
                                     joint_positions=q, static_tf=static, tf=tf))
    return path, stamps


def test_t_cd_over_a_realsense_tree(tmp_path: Path) -> None:
    opt = optical_rotation()
    color = _pose(Rotation.identity(), [0.0, 0.015, 0.0])
    static = [("camera_link", "camera_color_frame", color),
              ("camera_color_frame", "camera_color_optical_frame", opt),
              ("camera_link", "camera_depth_frame", np.eye(4)),
              ("camera_depth_frame", "camera_depth_optical_frame", opt),
              ("base_link", "camera_link", _pose(Rotation.identity(), [1.0, 0.0, 1.0]))]
    path, _ = _small_log(tmp_path / "rs.mcap", static, [])
    with LogReader(path) as r:
        T_cd = static_pose(r, "camera_color_optical_frame", "camera_depth_optical_frame")
        assert static_pose(r, "camera_color_optical_frame", "nowhere") is None
    want = np.linalg.inv(color @ opt) @ opt
    np.testing.assert_allclose(T_cd, want, atol=1e-12)
    # the depth camera 15 mm to the right of the colour one (optical x = −camera_link y)
    np.testing.assert_allclose(T_cd[:3, 3], [0.015, 0.0, 0.0], atol=1e-12)


def test_a_moving_mount_on_tf_is_interpolated_per_frame(tmp_path: Path) -> None:
    """``base_link → pan_link`` on /tf at 10 Hz (a pan unit), the camera fixed under it:
    T_bd at each frame is the slerped mount composed with the static part (scipy);
    frames past the last sample by more than the tolerance are skipped."""
    R0, R1 = Rotation.from_rotvec([0, 0, 0.0]), Rotation.from_rotvec([0, 0, 0.5])
    tf = [(1_000_000_000, "base_link", "pan_link", _pose(R0, [1.0, 0.0, 1.5])),
          (1_100_000_000, "base_link", "pan_link", _pose(R1, [1.0, 0.2, 1.5]))]
    static = [("pan_link", "camera_depth_optical_frame", optical_rotation())]
    path, stamps = _small_log(tmp_path / "pan.mcap", static, tf)
    with LogReader(path) as r:
        src = FrameSource(r, load_robot(), Topics(depth="/camera/depth/image_rect_raw"),
                          tolerance_ns=50_000_000)
        assert src.extrinsics.source == "tf"
        frames = list(src.frames())
    slerp = Slerp([1.0, 1.1], Rotation.concatenate([R0, R1]))
    for fr in frames[:3]:  # 1.00, 1.05, 1.10 s
        s = fr.stamp_ns / 1e9
        w = (s - 1.0) / 0.1
        want = _pose(slerp([s])[0], [1.0, 0.2 * w, 1.5]) @ optical_rotation()
        assert not fr.skipped, fr.skipped
        np.testing.assert_allclose(fr.T_bd, want, atol=1e-9)
    assert frames[3].stamp_ns == stamps[3]  # 1.15 s: 50 ms past the last sample: held
    assert not frames[3].skipped
    with LogReader(path) as r:
        src = FrameSource(r, load_robot(), Topics(depth="/camera/depth/image_rect_raw"),
                          tolerance_ns=20_000_000)
        last = list(src.frames())[3]
    assert last.skipped and "after its last sample" in last.skipped and last.T_bd is None
