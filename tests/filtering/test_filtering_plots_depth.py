"""``shapes_figure`` (``hri filter --plot``): the depth shown in metres for both encodings
(uint16 mm and float32 m), and the shapes' outlines through the camera's own
projection (a distorted lens included)."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.patches import Polygon

from hri_tools.config import Config
from hri_tools.filtering import RobotFilter, plots
from hri_tools.geometry.distortion import DistortedCamera, distort
from hri_tools.geometry.transforms import invert, transform_points

LENS = DistortedCamera(80, 60, 44.0, 44.0, 39.5, 29.5, "plumb_bob",
                       (-0.28, 0.07, 0.0015, -0.001, 0.0))


def _figures(monkeypatch, tmp_path, depth, camera, T_bd, shapes, labels):
    """The figures ``shapes_figure`` would save (captured instead of written)."""
    seen = []
    monkeypatch.setattr(plots, "_png", lambda fig, path: seen.append(fig) or path)
    plots.shapes_figure(depth, camera, T_bd, {"spheres": (shapes, labels)}, tmp_path / "p.png")
    assert len(seen) == 1
    return seen[0]


@pytest.fixture()
def frame(robot, default_pose):
    """The stand-in at q = 0 seen from the experiments' placement, random depths."""
    filt = RobotFilter.from_config(robot, Config(), "spheres")
    q = np.zeros(len(robot.lower))
    rng = np.random.default_rng(3)
    z = rng.uniform(0.5, 3.5, (LENS.height, LENS.width))
    z[rng.random(z.shape) < 0.1] = 0.0
    mm = np.rint(z * 1000).astype(np.uint16)
    return filt, q, mm, default_pose


def test_float32_metres_are_shown_as_metres(monkeypatch, tmp_path, frame) -> None:
    filt, q, mm, T_bd = frame
    metres = (mm.astype(np.float64) / 1000.0).astype(np.float32)
    res = filt(mm, LENS, T_bd, q)
    shown = []
    for depth in (mm, metres):
        fig = _figures(monkeypatch, tmp_path, depth, LENS, T_bd, res.shapes, res.labels)
        shown.append(np.ma.filled(fig.axes[0].images[0].get_array(), np.nan))
    expect = np.where(mm > 0, mm / 1000.0, np.nan)
    np.testing.assert_allclose(shown[0], expect, rtol=0, atol=1e-12, equal_nan=True)
    np.testing.assert_allclose(shown[1], expect, rtol=0, atol=1e-6, equal_nan=True)


def test_outlines_go_through_the_lens(monkeypatch, tmp_path, frame) -> None:
    """Each outline's vertices are surface points projected by the ROS/OpenCV forward
    model (``distort``, then K), not by K alone."""
    filt, q, mm, T_bd = frame
    res = filt(mm, LENS, T_bd, q)
    fig = _figures(monkeypatch, tmp_path, mm, LENS, T_bd, res.shapes, res.labels)
    polys = [p for p in fig.axes[0].patches if isinstance(p, Polygon)]
    assert polys, "no shape in view"
    T_db = invert(T_bd)
    n_checked = 0
    far_from_pinhole = 0.0
    for s in range(res.shapes.n_shapes):
        p = transform_points(T_db, plots._surface_points(res.shapes, s))
        if np.any(p[:, 2] <= 0.05):
            continue
        xd, yd = distort(p[:, 0] / p[:, 2], p[:, 1] / p[:, 2], LENS.k)
        uv = np.stack([LENS.fx * xd + LENS.cx, LENS.fy * yd + LENS.cy], -1)
        pin = LENS.pinhole().project(p)
        verts = polys[n_checked].get_xy()[:-1]
        # every vertex is one of the lens-projected surface points
        d = np.linalg.norm(verts[:, None, :] - uv[None], axis=-1).min(axis=1)
        assert d.max() < 1e-9
        far_from_pinhole = max(far_from_pinhole, float(np.abs(uv - pin).max()))
        n_checked += 1
    assert n_checked == len(polys)
    assert far_from_pinhole > 1.0  # the lens moves the outlines: the check can fail
