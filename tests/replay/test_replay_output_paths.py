"""The paths in ``replay.mcap``, read back with the official ``mcap`` reader and
``mcap_ros2``'s decoder (not ours), against the 100 Hz poses of the same file: each
``/replay/ee_path`` (``/replay/reference_path``) message holds samples of the path so
far, in order, from its first sample to the frame's current one, every sample so far
within √3 · the step of one of its points (brute force), and fewer points than the path
once it is long; on a path that repeats itself the selection stops growing, each sample
within √3 · the step of a kept one at or before it."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

from hri_tools.config import Config
from hri_tools.replay.output import PATH_STEP_M, path_samples, path_so_far, write_replay_log
from hri_tools.replay.run import ReplayOptions, replay_log

ROOT = Path(__file__).resolve().parents[2]
_F32_M = 1e-6  # float32 rounding of coordinates of about 1 m


def _read_mcap():
    here = str(ROOT / "tests" / "replay")
    if here not in sys.path:
        sys.path.insert(0, here)
    return importlib.import_module("mcap_tf_tree").read_mcap


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    """exp1's first 3 s replayed and written (one run); decoded."""
    run = replay_log(ROOT / "fixtures" / "exp1_closed_loop.mcap", Config(),
                     ReplayOptions(end=3.0, ground_truth=False), keep_clouds=True)
    path = write_replay_log(run, tmp_path_factory.mktemp("paths") / "replay.mcap", "d")
    return _read_mcap()(path, ["/replay/ee_path", "/replay/reference_path",
                               "/replay/ee_pose", "/replay/reference_pose"])


def _points(msg) -> np.ndarray:
    assert [f.name for f in msg.fields] == ["x", "y", "z"] and msg.point_step == 12
    return np.frombuffer(bytes(msg.data), "<f4").reshape(-1, 3)


def _in_order(got: np.ndarray, full: np.ndarray) -> None:
    """``got``'s rows are rows of ``full`` at increasing indices (the earliest ones)."""
    eq = np.all(got[:, None, :] == full[None, :, :], axis=2)
    after = -1
    for k in range(len(got)):
        j = np.flatnonzero(eq[k, after + 1:])
        assert len(j), f"point {k} is no sample after {after}"
        after += 1 + int(j[0])


def _covered(full: np.ndarray, got: np.ndarray) -> None:
    """Every sample of ``full`` lies within √3 · step of a point of ``got``."""
    d = np.linalg.norm(full[:, None, :] - got[None, :, :].astype(float), axis=2)
    assert d.min(axis=1).max() <= np.sqrt(3) * PATH_STEP_M + _F32_M


@pytest.mark.parametrize(("cloud", "pose"), [("/replay/ee_path", "/replay/ee_pose"),
                                             ("/replay/reference_path",
                                              "/replay/reference_pose")])
def test_each_path_message_is_the_path_so_far_thinned(log, cloud, pose):
    poses = log.messages[pose]
    t_pose = np.array([t for t, _ in poses])
    full = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                     for _, m in poses]).astype(np.float32)
    msgs = log.messages[cloud]
    assert len(msgs) > 50
    thinned = 0
    for k, (t, msg) in enumerate(msgs):
        n = int(np.searchsorted(t_pose, t, side="left")) + 1  # up to the first at or after
        got = _points(msg)
        # each point is a sample so far, in order, the first and the current included
        np.testing.assert_array_equal(got[[0, -1]], full[[0, n - 1]])
        _in_order(got, full[:n])
        if k % 7 == 0:
            _covered(full[:n].astype(float), got)
        thinned += len(got) < n // 2
    _covered(full[:n].astype(float), got)  # the last, the longest
    assert thinned > len(msgs) // 2  # the path is thinned once it is long


def test_a_repeated_loop_keeps_the_first_lap():
    """Five laps of a 0.1 m circle at 100 Hz (1 mm apart) keep about the first lap's
    points; every sample within √3 · step of a kept one at or before it."""
    a = np.linspace(0.0, 2 * np.pi, 629)[:-1]
    lap = np.c_[0.8 + 0.1 * np.cos(a), 0.5 + 0.1 * np.sin(a), np.full_like(a, 1.3)]
    path = np.concatenate([lap] * 5)
    kept = path_samples(path)
    one = path_samples(lap)
    assert kept[0] == 0 and np.all(np.diff(kept) > 0)
    assert len(kept) <= len(one) + 8 and len(one) < len(lap) // 1.5
    for n in (1, 2, len(lap), len(path)):
        where = path_so_far(kept, n)
        assert where[0] == 0 and where[-1] == n - 1 and np.all(np.diff(where) > 0)
        d = np.linalg.norm(path[:n, None, :] - path[where][None, :, :], axis=2)
        d[np.arange(n)[:, None] < where[None, :]] = np.inf
        assert d.min(axis=1).max() <= np.sqrt(3) * PATH_STEP_M
    assert path_so_far(kept, 0).size == 0 and path_samples(np.zeros((0, 3))).size == 0
