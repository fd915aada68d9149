"""Brute-force references: every point against every shape, written plainly.

These loop over all shapes, each test vectorised over all points, exactly as the
algorithms read (Algorithm I: every centre; Algorithm II: every link; Algorithm III:
every ellipsoid). They define the result the fast path must reproduce and are the
baseline of the benchmark.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hri_tools.filtering import labels as lab
from hri_tools.filtering.reach import Workspace
from hri_tools.filtering.shapes import ShapeSet
from hri_tools.sensing.cloud import Cloud

Array = NDArray[np.float64]


def owner_segment(shapes: ShapeSet, points: Array) -> NDArray[np.intp]:
    """Per point (N, 3), the highest index of a segment whose shapes contain it (the
    table lists each chain from base to tip, so the most distal link wins where
    shapes overlap at a joint); −1 if none."""
    out = np.full(points.shape[0], -1, dtype=np.intp)
    for s in range(shapes.n_shapes - 1, -1, -1):
        hit = (out < 0) & shapes.contains(points, s)
        out[hit] = shapes.segment[s]
    return out


def inside_any(shapes: ShapeSet, points: Array) -> NDArray[np.bool_]:
    """Per point, whether any shape contains it."""
    hit = np.zeros(points.shape[0], dtype=bool)
    for s in range(shapes.n_shapes):
        hit |= shapes.contains(points, s)
    return hit


def robot_codes(shapes: ShapeSet, points: Array) -> NDArray[np.uint16]:
    """Per point, the label code of its owner segment; 0 if none."""
    seg = owner_segment(shapes, points)
    return np.where(seg >= 0, shapes.codes[np.maximum(seg, 0)], 0).astype(np.uint16)


def crop_keep(points: Array, enlarged: ShapeSet, workspace: Workspace | None) -> NDArray[np.bool_]:
    """§4.3.3: inside the workspace (if given) and inside some enlarged shape."""
    keep = inside_any(enlarged, points)
    if workspace is not None:
        keep &= workspace.contains(points)
    return keep


def label_reference(cloud: Cloud, shapes: ShapeSet, enlarged: ShapeSet | None = None,
                    workspace: Workspace | None = None) -> lab.Labels:
    """The label image by brute force: range status, robot removal, then (when
    ``enlarged`` is given) the reach crop."""
    labels = np.full(cloud.shape, lab.KEPT, dtype=np.uint16)
    labels[cloud.status == 1] = lab.NO_READING
    labels[cloud.status == 2] = lab.OUT_OF_RANGE
    valid = cloud.valid
    pts = cloud.points[valid]
    codes = robot_codes(shapes, pts)
    out = np.where(codes > 0, codes, lab.KEPT).astype(np.uint16)
    if enlarged is not None:
        rest = codes == 0
        keep = crop_keep(pts[rest], enlarged, workspace)
        sub = out[rest]
        sub[~keep] = lab.OUT_OF_REACH
        out[rest] = sub
    labels[valid] = out
    return labels
