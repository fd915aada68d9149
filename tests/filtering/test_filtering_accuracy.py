"""Accuracy counts against ground truth, and the near-robot mask."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.filtering import FilterError, LinkSegments
from hri_tools.filtering import labels as lab
from hri_tools.filtering.accuracy import near_robot, robot_left_by_link, score, total

R, K, O, N, X = 5, lab.KEPT, lab.OUT_OF_REACH, lab.NO_READING, lab.OUT_OF_RANGE


def test_counts_by_hand() -> None:
    pred = np.array([[R, R, K, K, O, N], [R, K, R, O, X, R]], dtype=np.uint16)
    gt = np.array([[3, 3, 3, 0, 0, 3], [1000, 1000, 0, 1001, 3, 1002]], dtype=np.uint16)
    a = score(pred, gt)
    assert a.robot_points == 3 and a.robot_removed == 2 and a.robot_left == 1
    assert a.nonrobot_points == 7 and a.nonrobot_removed == 3
    assert a.obstacle_points == 4 and a.obstacle_removed == 2 and a.obstacle_cropped == 1
    assert a.recall == pytest.approx(2 / 3)
    assert a.precision == pytest.approx(2 / 5)
    assert a.iou == pytest.approx(2 / 6)
    assert a.false_removal_rate == pytest.approx(3 / 7)
    near = np.zeros_like(pred, dtype=bool)
    near[1, :3] = True
    b = score(pred, gt, near)
    assert (b.near_points, b.near_removed) == (3, 2)
    t = total([a, b])
    assert t.robot_points == 6 and t.near_points == 3
    assert robot_left_by_link(pred, gt, ("a", "b", "c")) == {"c": 1}
    d = t.as_dict()
    assert d["recall"] == pytest.approx(2 / 3) and d["robot_left"] == 2


def test_empty_rates_are_nan_and_shapes_must_match() -> None:
    a = score(np.full((2, 2), N, np.uint16), np.zeros((2, 2), np.uint16))
    assert np.isnan(a.recall) and np.isnan(a.precision)
    with pytest.raises(FilterError):
        score(np.zeros((2, 2), np.uint16), np.zeros((2, 3), np.uint16))


def test_near_robot_matches_a_plain_loop() -> None:
    rng = np.random.default_rng(0)
    ends = rng.uniform(-1, 1, (3, 2, 3))
    radii = rng.uniform(0.02, 0.1, 3)
    segs = LinkSegments(("a", "b", "c"), ("x", "y", "z"), np.ones(3, np.uint16), ends, radii)
    pts = rng.uniform(-1.5, 1.5, (20, 30, 3))
    pts[0, :5] = np.nan
    got = near_robot(pts, segs, 0.3)
    want = np.zeros((20, 30), bool)
    for i in range(20):
        for j in range(30):
            p = pts[i, j]
            if not np.isfinite(p).all():
                continue
            for (a, b), r in zip(ends, radii, strict=True):
                t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
                if np.linalg.norm(p - (a + t * (b - a))) - r < 0.3:
                    want[i, j] = True
    np.testing.assert_array_equal(got, want)
    assert 0 < want.sum() < want.size
