"""Robot removal on frames rendered by pybullet with ground-truth labels."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.config import from_dict
from hri_tools.filtering import RobotFilter
from hri_tools.filtering import labels as lab
from hri_tools.filtering.accuracy import score, total
from hri_tools.filtering.segments import segment_codes


@pytest.fixture(scope="module")
def frames(robot, scene, camera_pose, default_pose, kinect):
    """Six 160×120 frames: the default placement and random ones, random arms, and a
    ball (obstacle 0) 0.25 m from the left forearm."""
    rng = np.random.default_rng(21)
    cam = kinect.scaled(160, 120)
    ball = scene.add_sphere([3.0, 3.0, 3.0], 0.08)
    out = []
    for i in range(6):
        q = rng.uniform(robot.lower, robot.upper) * 0.6
        T = default_pose if i % 2 == 0 else camera_pose(rng)
        segs = robot.segments(q)
        k = segs.names.index("arm_left_link_4_u")
        mid = segs.ends[k].mean(axis=0)
        to_cam = T[:3, 3] - mid
        scene.move(ball, mid + 0.25 * to_cam / np.linalg.norm(to_cam))
        depth, gt = scene.render(cam, T, q)
        out.append((cam, T, q, depth, gt))
    scene.move(ball, [30.0, 30.0, 30.0])
    return out


@pytest.mark.parametrize("method,caps,min_recall", [
    ("spheres", False, 0.99), ("ellipsoids", False, 0.99), ("cylinders", True, 0.99),
    ("cylinders", False, 0.90)])
def test_recall_and_precision_on_rendered_frames(robot, frames, method, caps, min_recall) -> None:
    f = RobotFilter(robot, method, cylinder_caps=caps)
    acc = total(score(f(d, cam, T, q).labels, gt) for cam, T, q, d, gt in frames)
    assert acc.robot_points > 2000
    assert acc.recall >= min_recall
    assert acc.precision > 0.95
    assert acc.obstacle_points > 200
    assert acc.obstacle_removed < 0.02 * acc.obstacle_points  # the ball is not robot
    assert acc.obstacle_cropped == 0  # 0.25 m from the arm: within reach


def test_plain_cylinders_miss_the_joints(robot, frames) -> None:
    """Observation 1 leaves the joint housings out; caps (ours) put them back."""
    plain = RobotFilter(robot, "cylinders")
    capped = RobotFilter(robot, "cylinders", cylinder_caps=True)
    a = total(score(plain(d, c, T, q).labels, gt) for c, T, q, d, gt in frames)
    b = total(score(capped(d, c, T, q).labels, gt) for c, T, q, d, gt in frames)
    assert a.robot_left > 3 * b.robot_left


def test_labels_account_for_every_pixel(robot, frames) -> None:
    cam, T, q, depth, _gt = frames[0]
    depth = depth.copy()
    depth[:10] = 0.0  # no reading
    depth[10:20] = 4.5  # out of range
    res = RobotFilter(robot)(depth, cam, T, q)
    c = res.counts()
    assert sum(c.values()) == depth.size
    assert lab.unlabelled(res.labels) == 0
    assert np.all(res.labels[:10] == lab.NO_READING)
    assert np.all(res.labels[10:20] == lab.OUT_OF_RANGE)
    assert min(c.values()) > 0
    codes = set(np.unique(res.labels[res.robot_mask]).tolist())
    links = tuple(s.link for s in robot.config.segments.values())
    assert codes <= set(segment_codes(robot, links).tolist())
    assert res.kept_points().shape == (c["kept"], 3)
    assert res.removed_points().shape == (c["robot"], 3)
    assert np.isfinite(res.kept_points()).all()


def test_removed_pixels_carry_the_right_link(robot, frames) -> None:
    """Most removed pixels name the ground-truth link (or the link it is fixed to)."""
    f = RobotFilter(robot)
    body = {"torso_link_top": "torso_link_b1", "arm_left_link_tool0": "arm_left_link_7_t",
            "arm_left_target": "arm_left_link_7_t", "arm_right_link_tool0": "arm_right_link_7_t"}
    code = {ln: robot.links.index(body.get(ln, ln)) + 1 for ln in robot.links}
    agree = n = 0
    for cam, T, q, d, gt in frames:
        res = f(d, cam, T, q)
        m = res.robot_mask & (gt > 0) & (gt < 1000)
        want = np.array([code[robot.links[g - 1]] for g in gt[m]])
        agree += int((res.labels[m] == want).sum())
        n += int(m.sum())
    assert agree > 0.85 * n


def test_from_config_and_buffer_reuse(robot, frames) -> None:
    cfg = from_dict({"filter": {"method": "ellipsoids", "lam": 3, "padding": 0.01,
                                "reach_margin": 0.4}})
    f = RobotFilter.from_config(robot, cfg)
    assert (f.method, f.lam, f.padding, f.reach_margin) == ("ellipsoids", 3, 0.01, 0.4)
    cam, T, q, depth, _ = frames[1]
    first = f(depth, cam, T, q)
    expected = first.labels.copy()
    other = f(frames[3][3], cam, frames[3][1], frames[3][2])
    again = f(depth, cam, T, q, out=other)
    assert again.labels is other.labels
    np.testing.assert_array_equal(again.labels, expected)


def test_floor_below_min_height_is_out_of_reach(robot, frames) -> None:
    """With ``min_height`` the kept points below it become out of reach, on the fast
    path and the brute-force reference alike; nothing else changes."""
    from hri_tools.filtering import labels as lab

    cam, T, q, depth, _ = frames[0]
    plain = RobotFilter(robot, "spheres")
    floor = RobotFilter(robot, "spheres", min_height=1.0)  # high, so it bites
    a = plain(depth, cam, T, q).labels
    res = floor(depth, cam, T, q)
    low = res.cloud.points[..., 2] < 1.0
    moved = (a == lab.KEPT) & low
    assert moved.any()
    assert np.all(res.labels[moved] == lab.OUT_OF_REACH)
    assert np.array_equal(res.labels[~moved], a[~moved])
    assert np.array_equal(floor(depth, cam, T, q, reference=True).labels, res.labels)
