"""The per-pixel label image of robot removal: every pixel gets exactly one code.

Encoding (uint16, aligned with the depth image):

=========================  =================================================
code                       meaning
=========================  =================================================
``0`` (``NO_READING``)     depth 0 (or not finite): no reading
``1 .. 1999`` (robot)      removed as robot; the value is the index + 1 in
                           ``RobotModel.links`` of the link whose bounding
                           segment contains the point (the last such segment
                           in the table: the most distal); the same numbering
                           as the ground-truth ``/ground_truth/labels`` image
``2000`` (``KEPT``)        kept: an obstacle point near the robot
``2001`` (``OUT_OF_REACH``) valid, not robot, but outside the workspace or
                           outside the enlarged shapes (§4.3.3), or below
                           the floor height ``filter.min_height``
``2002`` (``OUT_OF_RANGE``) a reading outside the working range 0.4-4.0 m
=========================  =================================================

Codes 1000-1999 stay free of robot links in practice (ground truth uses 1000 + k
for obstacle k); the filter never writes them unless a robot has ≥ 1000 links.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

NO_READING = 0
ROBOT_MIN = 1
ROBOT_MAX = 1999
KEPT = 2000
OUT_OF_REACH = 2001
OUT_OF_RANGE = 2002

CLASS_NAMES = ("no_reading", "robot", "kept", "out_of_reach", "out_of_range")

Labels = NDArray[np.uint16]


def robot_mask(labels: Labels) -> NDArray[np.bool_]:
    """Pixels removed as robot."""
    return (labels >= ROBOT_MIN) & (labels <= ROBOT_MAX)


def kept_mask(labels: Labels) -> NDArray[np.bool_]:
    """Pixels kept as obstacles."""
    return labels == KEPT


def valid_mask(labels: Labels) -> NDArray[np.bool_]:
    """Pixels with a reading in range (robot, kept or out of reach)."""
    return (labels != NO_READING) & (labels != OUT_OF_RANGE)


def classify(labels: Labels) -> NDArray[np.uint8]:
    """Class index per pixel, in the order of :data:`CLASS_NAMES`."""
    out = np.zeros(labels.shape, dtype=np.uint8)
    out[robot_mask(labels)] = 1
    out[labels == KEPT] = 2
    out[labels == OUT_OF_REACH] = 3
    out[labels == OUT_OF_RANGE] = 4
    return out


def counts(labels: Labels) -> dict[str, int]:
    """Pixels per class; the values add up to the number of pixels."""
    c = np.bincount(classify(labels).ravel(), minlength=len(CLASS_NAMES))
    return {name: int(n) for name, n in zip(CLASS_NAMES, c, strict=True)}


def unlabelled(labels: Labels) -> int:
    """Pixels whose code is none of the documented ones (0 for a well-formed image)."""
    ok = (labels == NO_READING) | robot_mask(labels) | (labels == KEPT)
    ok |= (labels == OUT_OF_REACH) | (labels == OUT_OF_RANGE)
    return int((~ok).sum())


def link_names(labels: Labels, links: tuple[str, ...]) -> dict[str, int]:
    """Removed pixels per robot link name (links = ``RobotModel.links``)."""
    ids = labels[robot_mask(labels)].astype(np.intp)
    c = np.bincount(ids, minlength=len(links) + 1)
    return {links[i - 1]: int(c[i]) for i in range(1, len(links) + 1) if c[i]}
