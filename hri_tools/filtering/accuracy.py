"""Accuracy of robot removal against ground-truth labels.

Ground truth (``/ground_truth/labels``): 0 background, 1..L robot link (index in
``RobotModel.links`` + 1), 1000 + k obstacle k. Only pixels with a reading in range
(label robot, kept or out of reach) are points of the cloud and are counted.
Positives are robot points: a robot point left in the cloud is a false negative,
a background or obstacle point removed as robot a false positive.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, fields

import numpy as np
from numpy.typing import NDArray

from hri_tools.filtering import labels as lab
from hri_tools.filtering.errors import FilterError
from hri_tools.filtering.segments import LinkSegments
from hri_tools.geometry.segment import closest_point_on_segment

Array = NDArray[np.float64]

GT_OBSTACLE_MIN = 1000
NEAR_DISTANCE = 0.3  # m from a link's surface (segment distance − radius)


@dataclass(frozen=True)
class Accuracy:
    """Point counts of one or more frames; rates are properties."""

    robot_points: int = 0  # ground-truth robot points with a reading
    robot_removed: int = 0  # true positives
    nonrobot_points: int = 0  # background + obstacle points with a reading
    nonrobot_removed: int = 0  # false positives
    obstacle_points: int = 0
    obstacle_removed: int = 0  # obstacle points removed as robot
    obstacle_cropped: int = 0  # obstacle points dropped as out of reach
    near_points: int = 0  # non-robot points near the robot
    near_removed: int = 0

    @property
    def robot_left(self) -> int:
        """False negatives: robot points left in the cloud."""
        return self.robot_points - self.robot_removed

    @property
    def recall(self) -> float:
        """Share of robot points removed."""
        return _ratio(self.robot_removed, self.robot_points)

    @property
    def precision(self) -> float:
        """Share of removed points that are robot."""
        return _ratio(self.robot_removed, self.robot_removed + self.nonrobot_removed)

    @property
    def f1(self) -> float:
        """Harmonic mean of precision and recall."""
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r > 0 else float("nan")

    @property
    def iou(self) -> float:
        """Intersection over union of removed and robot points."""
        return _ratio(self.robot_removed, self.robot_points + self.nonrobot_removed)

    @property
    def false_removal_rate(self) -> float:
        """Share of non-robot points wrongly removed."""
        return _ratio(self.nonrobot_removed, self.nonrobot_points)

    @property
    def false_removal_rate_near(self) -> float:
        """Share of non-robot points near the robot wrongly removed."""
        return _ratio(self.near_removed, self.near_points)

    def __add__(self, other: Accuracy) -> Accuracy:
        return Accuracy(*(getattr(self, f.name) + getattr(other, f.name) for f in fields(self)))

    def as_dict(self) -> dict[str, float | str | None]:
        """Counts and rates; a rate without a denominator is None, with
        ``<rate>_null_reason`` beside it (strict JSON: no NaN)."""
        d: dict[str, float | str | None] = dict(asdict(self))
        d["robot_left"] = self.robot_left
        for name, reason in _NULL_REASONS.items():
            value = getattr(self, name)
            d[name] = None if math.isnan(value) else value
            if d[name] is None:
                d[f"{name}_null_reason"] = reason
        return d


#: Why each rate can be undefined (its denominator is zero).
_NULL_REASONS = {
    "recall": "no robot points",
    "precision": "nothing removed",
    "f1": "precision and recall undefined or both 0",
    "iou": "no robot points and nothing removed",
    "false_removal_rate": "no non-robot points",
    "false_removal_rate_near": "no non-robot points near the robot",
}


def _ratio(a: int, b: int) -> float:
    return a / b if b else float("nan")


def _check(pred: lab.Labels, gt: NDArray[np.integer]) -> None:
    if pred.shape != gt.shape:
        raise FilterError(f"ground-truth labels are {gt.shape[1]}×{gt.shape[0]} but the "
                          f"filter labels are {pred.shape[1]}×{pred.shape[0]}")


def gt_robot(gt: NDArray[np.integer]) -> NDArray[np.bool_]:
    """Ground-truth robot pixels (1 ≤ label < 1000)."""
    return (gt >= 1) & (gt < GT_OBSTACLE_MIN)


def score(pred: lab.Labels, gt: NDArray[np.integer],
          near: NDArray[np.bool_] | None = None) -> Accuracy:
    """Counts of one frame; ``near`` marks pixels near the robot (see :func:`near_robot`)."""
    gt = np.asarray(gt)
    _check(pred, gt)
    valid = lab.valid_mask(pred)
    removed = lab.robot_mask(pred) & valid
    robot = gt_robot(gt) & valid
    other = valid & ~robot
    obstacle = valid & (gt >= GT_OBSTACLE_MIN)
    near_other = other & near if near is not None else np.zeros_like(other)
    return Accuracy(
        robot_points=int(robot.sum()), robot_removed=int((removed & robot).sum()),
        nonrobot_points=int(other.sum()), nonrobot_removed=int((removed & other).sum()),
        obstacle_points=int(obstacle.sum()), obstacle_removed=int((removed & obstacle).sum()),
        obstacle_cropped=int((obstacle & (pred == lab.OUT_OF_REACH)).sum()),
        near_points=int(near_other.sum()), near_removed=int((removed & near_other).sum()))


def total(scores: Iterable[Accuracy]) -> Accuracy:
    """Sum of per-frame counts."""
    out = Accuracy()
    for s in scores:
        out = out + s
    return out


def near_robot(points: Array, segs: LinkSegments,
               distance: float = NEAR_DISTANCE) -> NDArray[np.bool_]:
    """Per point of an organised cloud (H, W, 3): closer than ``distance`` to some link's
    surface, i.e. segment distance (3.46) − radius < distance. NaN points are not near."""
    shape = points.shape[:-1]
    P = points.reshape(-1, 3)
    ok = np.all(np.isfinite(P), axis=1)
    near = np.zeros(P.shape[0], dtype=bool)
    Q = P[ok]
    hit = np.zeros(Q.shape[0], dtype=bool)
    for (p1, p2), r in zip(segs.ends, segs.radii, strict=True):
        _, eta = closest_point_on_segment(p1, p2, Q)
        hit |= eta - r < distance
    near[ok] = hit
    return near.reshape(shape)


def robot_left_by_link(pred: lab.Labels, gt: NDArray[np.integer],
                       links: tuple[str, ...]) -> dict[str, int]:
    """Robot points left in the cloud, per ground-truth link name."""
    gt = np.asarray(gt)
    _check(pred, gt)
    left = gt_robot(gt) & lab.valid_mask(pred) & ~lab.robot_mask(pred)
    c = np.bincount(gt[left].astype(np.intp), minlength=len(links) + 1)
    return {links[i - 1]: int(c[i]) for i in range(1, min(len(c), len(links) + 1)) if c[i]}
