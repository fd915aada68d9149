"""Shared helpers: a small synthetic log with every topic type, and its expected values."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from hri_tools.geometry import PinholeCamera, homogeneous, rpy_to_matrix
from hri_tools.logs import LogWriter
from hri_tools.robot import joint_names

_HERE = os.path.dirname(__file__)
if _HERE not in sys.path:  # for the helper modules beside this file (log_layouts)
    sys.path.insert(0, _HERE)

NAMES = joint_names()
H, W = 24, 32
DEPTH_CAM = PinholeCamera(W, H, 28.8, 28.8, 15.7, 11.7)
RGB_CAM = PinholeCamera(W, H, 26.2, 26.2, 15.9, 11.9)
FRAME_DT = 33_333_333
JOINT_DT = 10_000_000


def pose(seed: int) -> np.ndarray:
    """A deterministic, non-trivial 4x4 pose."""
    rng = np.random.default_rng(seed)
    return homogeneous(rpy_to_matrix(rng.uniform(-3, 3, 3)), rng.uniform(-2, 2, 3))


@dataclass
class Expected:
    """What :func:`write_sample_log` wrote."""

    depth: list[tuple[int, np.ndarray]] = field(default_factory=list)
    rgb: list[tuple[int, np.ndarray]] = field(default_factory=list)
    labels: list[tuple[int, np.ndarray]] = field(default_factory=list)
    joints: list[tuple[int, np.ndarray, np.ndarray]] = field(default_factory=list)
    tf: list[tuple[int, list[tuple[str, str, np.ndarray]]]] = field(default_factory=list)
    tf_static: list[tuple[str, str, np.ndarray]] = field(default_factory=list)
    camera_pose: list[tuple[int, np.ndarray]] = field(default_factory=list)
    obstacles: list[tuple[int, list[np.ndarray]]] = field(default_factory=list)
    targets: list[tuple[int, dict]] = field(default_factory=list)
    clouds: list[tuple[int, np.ndarray, np.ndarray]] = field(default_factory=list)
    metadata: dict[str, str] = field(default_factory=dict)


def write_sample_log(path: Path, n_frames: int = 10, seed: int = 0,
                     chunk_size: int = 4 * 1024 * 1024, **kwargs: object) -> Expected:
    """Write a log with every topic type: frames at 30 Hz, joint states at 100 Hz."""
    rng = np.random.default_rng(seed)
    exp = Expected(metadata={"source": "test", "scenario": "unit", "seed": str(seed)})
    with LogWriter(path, exp.metadata, chunk_size=chunk_size, **kwargs) as w:  # type: ignore[arg-type]
        exp.tf_static = [("camera_rgb_optical_frame", "camera_depth_optical_frame", pose(1))]
        w.write_tf(0, exp.tf_static, static=True)
        w.write_camera_info(0, DEPTH_CAM, "camera_depth_optical_frame",
                            "/camera/depth/camera_info")
        w.write_camera_info(0, RGB_CAM, "camera_rgb_optical_frame", "/camera/rgb/camera_info")
        t_end = n_frames * FRAME_DT
        joint_times = list(range(0, t_end + 2 * JOINT_DT, JOINT_DT))
        frame_times = [k * FRAME_DT for k in range(n_frames)]
        events = sorted([(t, 0) for t in joint_times] + [(t, 1) for t in frame_times])
        for t, kind in events:
            if kind == 0:
                q = np.sin(t * 1e-9 + np.arange(15))
                qd = np.cos(t * 1e-9 + np.arange(15))
                w.write_joint_state(t, NAMES, q, qd)
                exp.joints.append((t, q, qd))
                continue
            depth = rng.integers(0, 5000, (H, W)).astype(np.uint16)
            rgb = rng.integers(0, 256, (H, W, 3)).astype(np.uint8)
            labels = rng.integers(0, 20, (H, W)).astype(np.uint16)
            w.write_depth(t, depth, log_time_ns=t + 5_000_000)
            w.write_rgb(t, rgb)
            w.write_labels(t, labels)
            exp.depth.append((t, depth))
            exp.rgb.append((t, rgb))
            exp.labels.append((t, labels))
            tfs = [("base_link", f"link_{i}", pose(100 + t // FRAME_DT + i)) for i in range(3)]
            w.write_tf(t, tfs)
            exp.tf.append((t, tfs))
            T = pose(7)
            w.write_pose("/ground_truth/camera_pose", t, "base_link", T)
            exp.camera_pose.append((t, T))
            obs = [pose(200 + t // FRAME_DT), pose(300)]
            w.write_pose_array("/ground_truth/obstacles", t, "base_link", obs)
            exp.obstacles.append((t, obs))
            valid = bool(t // FRAME_DT % 3)
            target = {"u": 10.5 + t * 1e-9, "v": 7.25, "area": 31.0, "valid": valid,
                      "reason": "" if valid else "target not visible",
                      "position": np.array([0.1, -0.2, 1.5]) if valid else None}
            w.write_target_observation(t, **target)
            exp.targets.append((t, target))
            pts = rng.normal(size=(17, 3)).astype(np.float32)
            lab = rng.integers(0, 5, 17).astype(np.float32)
            w.write_pointcloud("/filter/cloud", t, "base_link", pts, fields={"label": lab})
            exp.clouds.append((t, pts, lab))
    return exp


@pytest.fixture(scope="module")
def sample_log(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Expected]:
    """A sample log shared by the tests of a module (do not modify it)."""
    path = tmp_path_factory.mktemp("logs") / "sample.mcap"
    return path, write_sample_log(path)


@pytest.fixture(scope="session")
def logkit() -> SimpleNamespace:
    """The helpers above, for test modules (conftest is not importable by name)."""
    return SimpleNamespace(write=write_sample_log, pose=pose, NAMES=NAMES, H=H, W=W,
                           DEPTH_CAM=DEPTH_CAM, RGB_CAM=RGB_CAM, FRAME_DT=FRAME_DT,
                           JOINT_DT=JOINT_DT)
