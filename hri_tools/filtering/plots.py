"""Figures: the method comparison, and each method's shapes over a depth frame (PNG)."""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from hri_tools.atomic import write_bytes
from hri_tools.filtering import labels as lab
from hri_tools.filtering.export import CLASS_COLORS
from hri_tools.filtering.shapes import ShapeSet
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import invert, transform_points
from hri_tools.sensing.cloud import depth_scale

Array = NDArray[np.float64]


def _png(fig: Figure, path: str | Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    return write_bytes(path, buf.getvalue())


def comparison_figure(rows: Sequence[Mapping[str, object]], path: str | Path,
                      title: str = "") -> Path:
    """Bars per method: ms per frame (fast removal, fast pipeline, brute-force removal;
    log scale) and the errors: robot points left, non-robot points removed (overall
    and near the robot), in % (symlog scale)."""
    fig = Figure(figsize=(10, 4.2))
    ax1, ax2 = fig.subplots(1, 2)
    names = [str(r["method"]) for r in rows]
    x = np.arange(len(rows))
    series = (("removal_ms", "removal (fast)"), ("pipeline_ms", "depth→…→crop (fast)"),
              ("brute_removal_ms", "removal (brute force)"))
    for k, (key, label) in enumerate(series):
        vals = [float(r[key]) for r in rows]  # type: ignore[arg-type]
        ax1.bar(x + (k - 1) * 0.27, vals, 0.27, label=label)
    ax1.set_yscale("log")
    ax1.set_xticks(x, names)
    ax1.set_ylabel("ms per frame (median)")
    ax1.legend(fontsize=8)
    ax1.grid(True, axis="y", alpha=0.3)
    acc = (("recall", "robot points left"), ("false_removal_rate", "non-robot removed"),
           ("false_removal_rate_near", "non-robot removed, near"))
    for k, (key, label) in enumerate(acc):
        vals = [100.0 * float(r[key]) for r in rows]  # type: ignore[arg-type]
        if key == "recall":
            vals = [100.0 - v for v in vals]
        ax2.bar(x + (k - 1) * 0.27, vals, 0.27, label=label)
    ax2.set_xticks(x, names)
    ax2.set_ylabel("% (lower is better)")
    ax2.set_yscale("symlog", linthresh=1.0)
    ax2.legend(fontsize=8)
    ax2.grid(True, axis="y", alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _png(fig, path)


def _surface_points(shapes: ShapeSet, s: int, n: int = 400) -> Array:
    """Points on shape ``s``'s surface (for its silhouette)."""
    rng = np.random.default_rng(s)
    d = rng.standard_normal((n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    m = shapes.method
    if m == "spheres":
        return shapes.centres[s] + shapes.radii[s] * d  # type: ignore[attr-defined]
    if m == "ellipsoids":
        R = shapes.frames[s]  # type: ignore[attr-defined]
        local = d * np.array([shapes.a[s], shapes.b[s], shapes.b[s]])  # type: ignore[attr-defined]
        return shapes.centres[s] + local @ R.T  # type: ignore[attr-defined]
    p1, p2, r = shapes.p1[s], shapes.p2[s], shapes.radii[s]  # type: ignore[attr-defined]
    axis = p2 - p1
    u = axis / max(np.linalg.norm(axis), 1e-12)
    perp = d - (d @ u)[:, None] * u
    perp /= np.maximum(np.linalg.norm(perp, axis=1), 1e-12)[:, None]
    t = rng.random(n)[:, None]
    return p1 + t * axis + r * perp


def _outline(shapes: ShapeSet, s: int, camera: PinholeCamera, T_db: Array) -> Array | None:
    """Convex outline (px) of shape ``s`` in the image, through ``camera.project`` (the
    lens distortion of a :class:`~hri_tools.geometry.distortion.DistortedCamera`
    included); None when part of it is behind or too near the camera (z ≤ 5 cm).
    ``T_db``: pose of the base frame in the depth optical frame."""
    p = transform_points(T_db, _surface_points(shapes, s))
    if np.any(p[:, 2] <= 0.05):
        return None
    uv = camera.project(p)
    try:
        hull = ConvexHull(uv)
    except QhullError:
        return None
    return uv[hull.vertices]


def shapes_figure(depth: NDArray[np.uint16] | NDArray[np.float32], camera: PinholeCamera,
                  T_bd: Array, results: Mapping[str, tuple[ShapeSet, lab.Labels]],
                  path: str | Path, title: str = "") -> Path:
    """One panel per method: the depth frame, pixels coloured by label class, and the
    silhouette of every shape.

    ``depth``: (H, W) uint16 millimetres or float metres (0: no reading,
    :func:`~hri_tools.sensing.cloud.depth_scale`); ``camera``: the camera it was read
    with (silhouettes through its ``project``, distortion included); ``T_bd``: pose of
    the depth optical frame in the base frame."""
    n = len(results)
    fig = Figure(figsize=(4.6 * n, 4.0))
    axes = np.atleast_1d(fig.subplots(1, n))
    T_db = invert(np.asarray(T_bd, dtype=float))
    z = np.asarray(depth, dtype=float) * depth_scale(np.asarray(depth), "plot depth")
    for ax, (method, (shapes, labels)) in zip(axes, results.items(), strict=True):
        ax.imshow(np.where(z > 0, z, np.nan), cmap="gray_r", vmin=0.4, vmax=4.0)
        rgba = np.zeros((*labels.shape, 4))
        cls = lab.classify(labels)
        rgba[..., :3] = CLASS_COLORS[cls] / 255.0
        rgba[..., 3] = np.where((cls == 1) | (cls == 2), 0.45, 0.0)
        ax.imshow(rgba)
        for s in range(shapes.n_shapes):
            poly = _outline(shapes, s, camera, T_db)
            if poly is not None:
                ax.add_patch(Polygon(poly, closed=True, fill=False, lw=0.6, ec="tab:red"))
        ax.set_xlim(0, camera.width - 1)
        ax.set_ylim(camera.height - 1, 0)
        counts = lab.counts(labels)
        ax.set_title(f"{method}: {shapes.n_shapes} shapes, {counts['robot']} px removed",
                     fontsize=9)
        ax.set_axis_off()
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _png(fig, path)
