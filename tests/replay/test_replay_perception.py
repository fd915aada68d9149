"""Perception with two robots (``remove_at="both"``) against a brute-force reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hri_tools.config import Config
from hri_tools.filtering import labels as lab
from hri_tools.filtering.logrun import log_extrinsics, log_frames
from hri_tools.logs import LogReader, schemas
from hri_tools.replay.perception import Perception, voxel_downsample

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


def test_both_removes_either_robot(robot) -> None:
    cfg = Config()
    per = Perception(robot, cfg, remove_at="both")
    rng = np.random.default_rng(3)
    checked = 0
    with LogReader(FIXTURES / "operator_approach.mcap") as r:
        ext = log_extrinsics(r)
        cam = r.image_camera(schemas.DEPTH_TOPIC).camera
        for k, fr in enumerate(log_frames(r, robot, ext)):
            if fr.skipped or k % 7:
                continue
            q_rep = np.clip(fr.q + rng.normal(0, 0.15, robot.n), robot.lower, robot.upper)
            got = per(fr.depth_mm, cam, fr.T_bd, fr.q, q_rep, with_removed=True)
            res = per.filter(fr.depth_mm, cam, fr.T_bd, q_rep)
            pts = res.cloud.points[res.labels == lab.KEPT]
            shapes = per.filter.shapes(fr.q)
            hit = np.zeros(len(pts), dtype=bool)
            for s in range(shapes.n_shapes):
                hit |= shapes.contains(pts, s)
            assert got.kept == int((~hit).sum())
            assert got.removed == int(res.robot_mask.sum() + hit.sum())
            np.testing.assert_array_equal(got.points, voxel_downsample(pts[~hit], per.voxel))
            checked += int(hit.sum())
    assert checked > 0  # the logged robot did remove some of the replayed one's points


def test_sorted_rows_is_lexsort_order() -> None:
    from hri_tools.replay.perception import _sorted_rows

    rng = np.random.default_rng(0)
    for n in (0, 1, 2, 7, 300):
        a = rng.integers(0, 4, (n, 3)).astype(float) * 0.5  # many ties in x and y
        np.testing.assert_array_equal(_sorted_rows(a), a[np.lexsort((a[:, 2], a[:, 1], a[:, 0]))])
