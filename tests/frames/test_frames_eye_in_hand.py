"""Eye-in-hand (:mod:`eye_in_hand`): the camera pose composed from the hand's FK at each
frame's interpolated joint state and /tf_static, and each method removing ≥ 99 % of the
robot's visible pixels and ≤ 0.5 % of the box beside it (pybullet's segmentation as the
truth), in the library and through ``hri filter``'s output log."""

from __future__ import annotations

import json

import numpy as np
import pytest
from eye_in_hand import DEPTH_TOPIC, MIN_RANGE, make_eye_in_hand

from hri_tools import config as cfg
from hri_tools.filtering.export import LABELS_TOPIC
from hri_tools.filtering.labels import robot_mask
from hri_tools.filtering.pipeline import RobotFilter
from hri_tools.filtering.shapes import METHODS
from hri_tools.frames import FrameSource, Topics
from hri_tools.logs import LogReader


@pytest.fixture(scope="module")
def eih(tmp_path_factory):
    return make_eye_in_hand(tmp_path_factory.mktemp("eye_in_hand"))


def test_the_camera_pose_follows_the_hand(eih) -> None:
    with LogReader(eih.log) as r:
        src = FrameSource(r, eih.model, Topics(depth=DEPTH_TOPIC))
        assert src.extrinsics.source == "tf" and src.extrinsics.chain.link == "panda_hand"
        frames = list(src.frames())
    assert len(frames) == len(eih.T_bd) and not any(f.skipped for f in frames)
    for fr, T in zip(frames, eih.T_bd, strict=True):
        np.testing.assert_allclose(fr.T_bd, T, atol=1e-6)
    moved = np.linalg.norm(eih.T_bd[-1][:3, 3] - eih.T_bd[0][:3, 3])
    assert moved > 0.2  # the camera moves with the arm


def test_each_method_removes_the_visible_links(eih) -> None:
    c = cfg.from_dict(eih.config_data)
    with LogReader(eih.log) as r:
        src = FrameSource(r, eih.model, Topics(depth=DEPTH_TOPIC))
        frames = list(src.frames())
        camera = src.camera
    n_robot = int(sum(m.sum() for m in eih.robot_px))
    assert n_robot > 5000, n_robot  # the hand and fingers fill a good part of the view
    assert all(m.sum() > 300 for m in eih.robot_px)
    n_box = int(sum(m.sum() for m in eih.box_px))
    assert all(m.sum() > 1000 for m in eih.box_px)  # a remove-everything filter fails
    for method in METHODS:
        f = RobotFilter(eih.model, method, 5, table=c.robot.segments, reach_margin=None,
                        min_range=MIN_RANGE, max_range=10.0, cylinder_caps=True)
        hit = wrong = 0
        for fr, truth, box in zip(frames, eih.robot_px, eih.box_px, strict=True):
            mask = f(fr.depth, camera, fr.T_bd, fr.q).robot_mask
            hit += int((mask & truth).sum())
            wrong += int((mask & box).sum())
        assert hit / n_robot >= 0.99, (method, hit / n_robot)
        assert wrong / n_box <= 0.005, (method, wrong / n_box)


def test_hri_filter_on_the_eye_in_hand_log(eih, hri_cli, tmp_path) -> None:
    """Recall and the box's false removals from the output log's label images."""
    out_log = tmp_path / "filtered.mcap"
    code, out, err = hri_cli("filter", eih.log, "--config", eih.config, "--method", "spheres",
                             "-o", out_log, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["filtered"] == len(eih.T_bd) and d["extrinsics"]["source"] == "tf"
    assert "panda_hand by FK" in d["extrinsics"]["detail"]
    with LogReader(out_log) as r:
        robot = [robot_mask(f.array) for f in r.images(LABELS_TOPIC)]
    assert len(robot) == len(eih.robot_px)
    hit = sum(int((m & t).sum()) for m, t in zip(robot, eih.robot_px, strict=True))
    wrong = sum(int((m & b).sum()) for m, b in zip(robot, eih.box_px, strict=True))
    assert hit >= 0.99 * sum(int(m.sum()) for m in eih.robot_px)
    assert wrong <= 0.005 * sum(int(m.sum()) for m in eih.box_px)
