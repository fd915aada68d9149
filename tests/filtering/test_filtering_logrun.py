"""Filtering logs: extrinsics sources, joint states per frame, every fixture frame."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from hri_tools.errors import InputError
from hri_tools.filtering import METHODS, RobotFilter
from hri_tools.filtering.accuracy import score, total
from hri_tools.filtering.logrun import LogFrame, filter_frames
from hri_tools.filtering.reference import label_reference
from hri_tools.frames import FramesError, FrameSource, joint_order
from hri_tools.logs import LogReader, schemas
from hri_tools.sensing import depth_to_cloud

ROOT = Path(__file__).resolve().parents[2]
# the scripted recordings, which carry ground-truth labels (the closed-loop
# fixtures exp*_closed_loop.mcap do not, to stay small)
FIXTURES = sorted(p for p in (ROOT / "fixtures").glob("*.mcap")
                  if not p.stem.endswith("_closed_loop"))
assert FIXTURES, f"no fixture logs in {ROOT / 'fixtures'}"  # a hard dependency: fail, never skip


def _robot_for(fixture: Path, default):
    """The fixture's robot: its profile ``fixtures/<robot>.yaml`` when the log names
    another robot (panda_approach.mcap: panda.yaml), else the stand-in."""
    from hri_tools import config as cfg
    from hri_tools.robot import load_robot

    with LogReader(fixture) as r:
        name = r.hri_metadata.get("robot", "")
    profile = ROOT / "fixtures" / f"{name}.yaml"
    return load_robot(cfg.load(profile).robot) if name and profile.is_file() else default


def test_extrinsics_sources(tmp_path: Path, robot, small_log) -> None:
    src = FIXTURES[0]
    with LogReader(small_log(tmp_path / "a.mcap", src)) as r:
        a = FrameSource(r, robot).extrinsics
        assert a.source == "tf_static" and a.T_bd is not None
    with LogReader(small_log(tmp_path / "b.mcap", src, tf_static=False)) as r:
        b = FrameSource(r, robot).extrinsics
        assert b.source == "ground_truth"
        stamp = next(iter(r.images(schemas.DEPTH_TOPIC))).stamp_ns
        np.testing.assert_allclose(b.at(stamp).T, a.T_bd, atol=1e-6)
    with LogReader(small_log(tmp_path / "c.mcap", src, tf_static=False,
                             ground_truth=False)) as r, pytest.raises(FramesError) as exc:
        FrameSource(r, robot)
    assert isinstance(exc.value, InputError) and "not in the TF tree" in str(exc.value)
    assert exc.value.frame == schemas.DEPTH_FRAME and exc.value.topic == schemas.DEPTH_TOPIC


def test_missing_joints_and_gaps(tmp_path: Path, robot, small_log) -> None:
    src = FIXTURES[0]
    with LogReader(small_log(tmp_path / "d.mcap", src, drop_joint="arm_right_joint_4_u")) as r, \
            pytest.raises(FramesError, match="arm_right_joint_4_u"):
        joint_order(r, robot)
    with LogReader(src) as r:
        stamps = [f.stamp_ns for f in r.images(schemas.DEPTH_TOPIC)][:5]
    gap = (stamps[2] - 40_000_000, stamps[2] + 40_000_000)  # no joint state near frame 2
    with LogReader(small_log(tmp_path / "e.mcap", src, n=5, joint_gap=gap)) as r:
        frames = list(FrameSource(r, robot).frames())
    skipped = [bool(f.skipped) for f in frames]
    assert skipped[0] is False and skipped[2] is True and skipped[4] is False
    assert frames[2].skipped.startswith("joint state") and frames[2].q is None
    assert frames[0].q.shape == (robot.n,)


def test_filter_frames_passes_skipped_frames_and_times_the_rest(tmp_path: Path, robot,
                                                                small_log) -> None:
    src = FIXTURES[0]
    with LogReader(src) as r:
        stamps = [f.stamp_ns for f in r.images(schemas.DEPTH_TOPIC)][:5]
    gap = (stamps[2] - 40_000_000, stamps[2] + 40_000_000)
    with LogReader(small_log(tmp_path / "f.mcap", src, n=5, joint_gap=gap)) as r:
        s = FrameSource(r, robot)
        out = list(filter_frames(s.frames(), RobotFilter(robot, "spheres"), s.camera))
    assert all(isinstance(f, LogFrame) for f in out)
    assert out[2].skipped and out[2].result is None
    assert out[4].result is not None and out[4].seconds > 0
    assert out[4].result.labels.shape == out[4].depth.shape


@pytest.mark.parametrize("fixture", FIXTURES, ids=lambda p: p.stem)
def test_fast_path_equals_reference_on_fixture_frames(robot, fixture: Path) -> None:
    """12 frames spread over each log by default (every frame of a 12-frame stride:
    the whole motion, each pose far from the others); HRI_FULL_FIXTURE_CHECK=1 checks
    every frame."""
    robot = _robot_for(fixture, robot)
    filters = {m: RobotFilter(robot, m) for m in METHODS}
    n = 0
    with LogReader(fixture) as r:
        frames = r.topics[schemas.DEPTH_TOPIC].count
        step = 1 if os.environ.get("HRI_FULL_FIXTURE_CHECK") else max(1, frames // 12)
        cam = r.image_camera().camera
        for k, fr in enumerate(FrameSource(r, robot).frames()):
            if k % step or fr.skipped:
                continue
            cloud = depth_to_cloud(fr.depth, cam, fr.T_bd)
            for f in filters.values():
                labels, shapes = f.label_cloud(cloud, cam, fr.T_bd, fr.q)
                ref = label_reference(cloud, shapes, shapes.enlarged(f.reach_margin),
                                      f.workspace)
                np.testing.assert_array_equal(labels, ref)
            n += 1
    assert n >= 10


@pytest.mark.parametrize("fixture", [f for f in FIXTURES if _robot_for(f, None) is None],
                         ids=lambda p: p.stem)
def test_default_methods_remove_the_robot_on_fixtures(robot, fixture: Path) -> None:
    """The stand-in's fixtures (another robot's have their own bars, docs/own-robot.md):
    ≥ 99 % of the ground-truth robot points go, for spheres, ellipsoids and capped
    cylinders; plain cylinders (Observation 1) leave the joints (≥ 95 %)."""
    variants = {"spheres": RobotFilter(robot, "spheres"),
                "ellipsoids": RobotFilter(robot, "ellipsoids"),
                "cylinders+caps": RobotFilter(robot, "cylinders", cylinder_caps=True),
                "cylinders": RobotFilter(robot, "cylinders")}
    scores: dict[str, list] = {k: [] for k in variants}
    with LogReader(fixture) as r:
        cam = r.image_camera().camera
        for k, fr in enumerate(FrameSource(r, robot).frames(with_labels=True)):
            if k % 3 or fr.skipped:
                continue
            assert fr.gt is not None
            for name, f in variants.items():
                scores[name].append(score(f(fr.depth, cam, fr.T_bd, fr.q).labels, fr.gt))
    for name, s in scores.items():
        acc = total(s)
        assert acc.robot_points > 10_000
        assert acc.recall >= (0.95 if name == "cylinders" else 0.99), (name, acc.recall)
        assert acc.precision > 0.98, name
        assert acc.obstacle_removed <= 0.01 * max(acc.obstacle_points, 1), name
