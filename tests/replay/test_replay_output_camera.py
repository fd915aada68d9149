"""The depth camera in ``replay.mcap``, read back with the official ``mcap`` reader: a
moving (eye-in-hand) camera on ``/tf`` at each processed frame under the robot's root,
its composed pose equal to the run's per-frame T_bd and to pybullet's camera pose; a
fixed camera once on ``/tf_static``, never on ``/tf``."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

from hri_tools import config as cfg
from hri_tools.logs import schemas
from hri_tools.replay.output import write_replay_log
from hri_tools.replay.run import ReplayOptions, replay_log
from hri_tools.robot import load_robot

ROOT = Path(__file__).resolve().parents[2]
CAMERA = schemas.DEPTH_FRAME


def _helper(folder: str, name: str):
    """The test helper ``tests/<folder>/<name>.py``, imported from its folder."""
    here = str(ROOT / "tests" / folder)
    if here not in sys.path:
        sys.path.insert(0, here)
    return importlib.import_module(name)


# the official mcap reader and mcap_ros2's decoder (not ours)
_tf = _helper("replay", "mcap_tf_tree")
edges_at, parents, pose_in, read_mcap, stamp_ns = (
    _tf.edges_at, _tf.parents, _tf.pose_in, _tf.read_mcap, _tf.stamp_ns)


@pytest.fixture(scope="module")
def moving(tmp_path_factory):
    folder = tmp_path_factory.mktemp("eye_in_hand_replay")
    # a Panda with a camera under its hand, written by the official mcap writer
    eih = _helper("frames", "eye_in_hand").make_eye_in_hand(folder)
    config = cfg.from_dict(eih.config_data)
    run = replay_log(eih.log, config, ReplayOptions(ground_truth=False))
    out = write_replay_log(run, folder / "replay.mcap", config.digest())
    return eih, config, run, read_mcap(out, ["/tf", "/tf_static"])


def test_the_run_keeps_each_frames_camera_pose(moving) -> None:
    eih, _, run, _ = moving
    assert run.T_bd is None  # looked up per frame
    assert run.T_bd_frames.shape == (len(eih.T_bd), 4, 4)
    np.testing.assert_allclose(run.T_bd_t, np.asarray(run.frames.t), rtol=0, atol=0)
    # the pose pybullet rendered each frame from (an independent FK)
    np.testing.assert_allclose(run.T_bd_frames, np.array(eih.T_bd), atol=1e-6)


def test_a_moving_camera_is_on_tf_at_each_frame(moving) -> None:
    _, config, run, log = moving
    root = load_robot(config.robot).root
    assert parents(log)[CAMERA] == {root}  # one parent, on /tf only
    assert not any(ts.child_frame_id == CAMERA
                   for _, m in log.messages["/tf_static"] for ts in m.transforms)
    stamps = [stamp_ns(ts.header) for _, m in log.messages["/tf"] for ts in m.transforms
              if ts.child_frame_id == CAMERA]
    frame_ns = [round(t * 1e9) for t in run.T_bd_t]
    assert stamps == frame_ns
    for t_ns, T in zip(frame_ns, run.T_bd_frames, strict=True):
        np.testing.assert_allclose(pose_in(edges_at(log, t_ns), CAMERA, root), T, atol=1e-9)
    moved = np.linalg.norm(run.T_bd_frames[-1][:3, 3] - run.T_bd_frames[0][:3, 3])
    assert moved > 0.2  # the poses differ: not one pose written again


def test_a_fixed_camera_is_on_tf_static_once(tmp_path) -> None:
    log_path = ROOT / "fixtures" / "exp1_closed_loop.mcap"
    config = cfg.Config()
    run = replay_log(log_path, config, ReplayOptions(end=0.3, ground_truth=False))
    assert run.T_bd is not None and len(run.T_bd_t) >= 5
    np.testing.assert_allclose(run.T_bd_frames, np.broadcast_to(run.T_bd, run.T_bd_frames.shape))
    log = read_mcap(write_replay_log(run, tmp_path / "replay.mcap", config.digest()),
                    ["/tf", "/tf_static"])
    root = load_robot(config.robot).root
    static = [ts for _, m in log.messages["/tf_static"] for ts in m.transforms
              if ts.child_frame_id == CAMERA]
    assert len(static) == 1 and static[0].header.frame_id == root
    assert parents(log)[CAMERA] == {root}  # and nothing on /tf
    t_ns = round(run.T_bd_t[-1] * 1e9)
    np.testing.assert_allclose(pose_in(edges_at(log, t_ns), CAMERA, root), run.T_bd, atol=1e-9)
