"""The fast path: robot removal and reach crop on an organised cloud, testing only
the pixels in each shape's image window (compiled kernels in :mod:`kernels`).

Gives exactly the label image of :func:`reference.label_reference` (the windows are
conservative and the inside tests are the same arithmetic).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hri_tools.filtering import kernels as kern
from hri_tools.filtering import labels as lab
from hri_tools.filtering.cylinders import Cylinders
from hri_tools.filtering.ellipsoids import Ellipsoids
from hri_tools.filtering.reach import Workspace
from hri_tools.filtering.shapes import ShapeSet
from hri_tools.filtering.spheres import Spheres
from hri_tools.filtering.windows import EPS, pixel_windows, segment_windows
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import invert
from hri_tools.sensing.cloud import Cloud
from hri_tools.sensing.noise import MAX_RANGE, MIN_RANGE
from hri_tools.sensing.parallel import kernel_threads

Array = NDArray[np.float64]


def shape_windows(shapes: ShapeSet, camera: PinholeCamera, T_bd: Array,
                  zmin: float = MIN_RANGE, zmax: float = MAX_RANGE) -> NDArray[np.int64]:
    """Pixel window [u0, u1, v0, v1) of every shape (S, 4)."""
    lo, hi = shapes.aabb(invert(T_bd))
    return pixel_windows(lo, hi, camera, zmin, zmax)


def initial_labels(cloud: Cloud, out: lab.Labels | None = None,
                   threads: int | None = None) -> lab.Labels:
    """Labels from the cloud status: valid pixels start as ``KEPT`` candidates."""
    if out is None or out.shape != cloud.shape:
        out = np.empty(cloud.shape, dtype=np.uint16)
    with kernel_threads(threads):
        kern.init_labels(cloud.status, out, lab.KEPT, lab.NO_READING, lab.OUT_OF_RANGE)
    return out


def remove_robot(cloud: Cloud, labels: lab.Labels, shapes: ShapeSet, camera: PinholeCamera,
                 T_bd: Array, zmin: float = MIN_RANGE, zmax: float = MAX_RANGE,
                 threads: int | None = None) -> None:
    """Relabel, in place, the ``KEPT`` pixels inside a shape with the segment's code."""
    win = shape_windows(shapes, camera, T_bd, zmin, zmax)
    codes = np.ascontiguousarray(shapes.codes[shapes.segment])
    with kernel_threads(threads):
        _remove(cloud.points, labels, shapes, win, codes)


def _remove(P: Array, labels: lab.Labels, shapes: ShapeSet, win: NDArray[np.int64],
            codes: NDArray[np.uint16]) -> None:
    if isinstance(shapes, Spheres):
        kern.remove_spheres(P, labels, win, shapes.centres, shapes.r2, codes, lab.KEPT)
    elif isinstance(shapes, Cylinders):
        kern.remove_cylinders(P, labels, win, shapes.p1, shapes.p2, shapes.dd, shapes.r2dd,
                              codes, lab.KEPT)
    elif isinstance(shapes, Ellipsoids):
        kern.remove_ellipsoids(P, labels, win, shapes.centres, shapes.frames, shapes.ia2,
                               shapes.ib2, codes, lab.KEPT)
    else:  # pragma: no cover - the three methods are the only shape sets
        raise TypeError(type(shapes).__name__)


TILE = 16  # px, side of the square tiles of the reach crop


def _axis_terms(shapes: ShapeSet, reach: Array) -> tuple[Array, Array, Array, Array]:
    """p1, d = p2 − p1, e = d/‖d‖² per segment, and the squared radius of a capsule
    around each segment that holds all its shapes (``reach`` = max distance of a
    shape point from its centre), inflated so that the cull is conservative."""
    p1 = np.ascontiguousarray(shapes.seg_ends[:, 0])
    d = np.ascontiguousarray(shapes.seg_ends[:, 1] - shapes.seg_ends[:, 0])
    dd = np.einsum("ij,ij->i", d, d)
    e = np.divide(d, dd[:, None], out=np.zeros_like(d), where=dd[:, None] > 0)
    r = np.zeros(len(p1))
    starts = np.searchsorted(shapes.segment, np.arange(len(p1)))
    has = np.bincount(shapes.segment, minlength=len(p1)) > 0
    if has.any():
        r[has] = np.maximum.reduceat(reach, starts[has])
    cap2 = (r + EPS) ** 2
    return p1, d, np.ascontiguousarray(e), cap2


def segment_boxes(shapes: ShapeSet) -> Array:
    """Per segment, the base-frame box (K, 2, 3) around all its shapes, padded by EPS."""
    lo, hi = shapes.aabb(np.eye(4))
    n_seg = shapes.seg_ends.shape[0]
    box = np.empty((n_seg, 2, 3))
    box[:, 0] = np.inf
    box[:, 1] = -np.inf
    starts = np.searchsorted(shapes.segment, np.arange(n_seg))
    has = np.bincount(shapes.segment, minlength=n_seg) > 0
    if has.any():
        box[has, 0] = np.minimum.reduceat(lo, starts[has], axis=0) - EPS
        box[has, 1] = np.maximum.reduceat(hi, starts[has], axis=0) + EPS
    return box


def crop(cloud: Cloud, labels: lab.Labels, enlarged: ShapeSet, workspace: Workspace | None,
         camera: PinholeCamera, T_bd: Array, zmin: float = MIN_RANGE,
         zmax: float = MAX_RANGE, threads: int | None = None) -> None:
    """§4.3.3 in place: ``KEPT`` pixels outside the workspace or outside every enlarged
    shape become ``OUT_OF_REACH``."""
    with kernel_threads(threads):
        _crop(cloud, labels, enlarged, workspace, camera, T_bd, zmin, zmax)


def _crop(cloud: Cloud, labels: lab.Labels, enlarged: ShapeSet, workspace: Workspace | None,
          camera: PinholeCamera, T_bd: Array, zmin: float, zmax: float) -> None:
    win = shape_windows(enlarged, camera, T_bd, zmin, zmax)
    n_seg = enlarged.seg_ends.shape[0]
    segwin = segment_windows(win, enlarged.segment, n_seg)
    box = segment_boxes(enlarged)
    if workspace is None:
        wc, wr2 = np.zeros(3), np.inf
    else:
        wc, wr2 = np.asarray(workspace.centre, dtype=float), workspace.radius * workspace.radius
    use = cloud.roi is not None and workspace is not None and \
        cloud.roi[1] == workspace.radius and np.array_equal(cloud.roi[0], wc)
    P, S = cloud.points, cloud.status
    if isinstance(enlarged, Spheres):
        p1, d, e, cap2 = _axis_terms(enlarged, enlarged.radii)
        kern.crop_spheres(P, labels, S, use, segwin, box, wc, wr2, p1, d, e, cap2,
                          enlarged.lam, enlarged.centres, enlarged.r2, lab.KEPT,
                          lab.OUT_OF_REACH, TILE)
    elif isinstance(enlarged, Ellipsoids):
        p1, d, e, cap2 = _axis_terms(enlarged, np.maximum(enlarged.a, enlarged.b))
        kern.crop_ellipsoids(P, labels, S, use, segwin, box, wc, wr2, p1, d, e, cap2,
                             enlarged.lam, enlarged.centres, enlarged.frames, enlarged.ia2,
                             enlarged.ib2, lab.KEPT, lab.OUT_OF_REACH, TILE)
    elif isinstance(enlarged, Cylinders):
        kern.crop_cylinders(P, labels, S, use, segwin, box, wc, wr2, enlarged.p1,
                            enlarged.p2, enlarged.dd, enlarged.r2dd, lab.KEPT,
                            lab.OUT_OF_REACH, TILE)
    else:  # pragma: no cover
        raise TypeError(type(enlarged).__name__)
