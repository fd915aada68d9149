"""Depth → cloud (4.12): compiled path vs numpy reference, gating, geometry, errors."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.errors import InputError
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import invert, rpy_to_matrix, transform_points
from hri_tools.sensing import (
    NO_READING,
    OUT_OF_RANGE,
    VALID,
    SensingError,
    depth_to_cloud,
    depth_to_cloud_reference,
)

CAM = PinholeCamera(64, 48, 57.58, 57.58, 31.45, 23.55)


def _pose(rng: np.random.Generator) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(rng.uniform(-np.pi, np.pi, 3))
    T[:3, 3] = rng.uniform(-2, 2, 3)
    return T


@pytest.mark.parametrize("dtype", [np.uint16, np.float32, np.float64])
def test_cloud_matches_reference(dtype: type) -> None:
    rng = np.random.default_rng(1)
    T = _pose(rng)
    if dtype == np.uint16:
        depth = rng.integers(0, 5000, size=(48, 64)).astype(np.uint16)
        depth[rng.random((48, 64)) < 0.1] = 0
    else:
        depth = rng.uniform(0.0, 5.0, size=(48, 64)).astype(dtype)
        depth[rng.random((48, 64)) < 0.1] = np.nan
        depth[rng.random((48, 64)) < 0.1] = 0.0
    fast = depth_to_cloud(depth, CAM, T)
    ref = depth_to_cloud_reference(depth, CAM, T)
    np.testing.assert_array_equal(fast.status, ref.status)
    ok = fast.valid
    assert ok.sum() > 1000
    np.testing.assert_allclose(fast.points[ok], ref.points[ok], atol=1e-12)
    assert np.isnan(fast.points[~ok]).all()


def test_gating_is_inclusive_and_zero_is_no_reading() -> None:
    depth = np.zeros((48, 64), dtype=np.uint16)
    depth[0, :5] = [0, 399, 400, 4000, 4001]
    c = depth_to_cloud(depth, CAM, np.eye(4))
    assert list(c.status[0, :5]) == [NO_READING, OUT_OF_RANGE, VALID, VALID, OUT_OF_RANGE]
    c2 = depth_to_cloud(depth, CAM, np.eye(4), min_range=0.3, max_range=5.0)
    assert list(c2.status[0, :5]) == [NO_READING, VALID, VALID, VALID, VALID]


def test_points_project_back_to_their_pixels() -> None:
    rng = np.random.default_rng(2)
    T = _pose(rng)
    depth = rng.uniform(0.5, 3.5, size=(48, 64))
    c = depth_to_cloud(depth, CAM, T)
    p_d = transform_points(invert(T), c.points.reshape(-1, 3))
    uv = CAM.project(p_d)
    v, u = np.mgrid[0:48, 0:64]
    np.testing.assert_allclose(uv[:, 0], u.ravel(), atol=1e-9)
    np.testing.assert_allclose(uv[:, 1], v.ravel(), atol=1e-9)
    np.testing.assert_allclose(p_d[:, 2], depth.ravel(), atol=1e-12)


def test_millimetres_are_scaled() -> None:
    depth = np.full((48, 64), 1500, dtype=np.uint16)
    c = depth_to_cloud(depth, CAM, np.eye(4))
    v, u = 23, 31
    expected = CAM.back_project(u, v, 1.5)
    np.testing.assert_allclose(c.points[v, u], expected, atol=1e-12)


def test_out_buffers_are_reused() -> None:
    rng = np.random.default_rng(3)
    depth = rng.uniform(0.3, 4.5, size=(48, 64))
    a = depth_to_cloud(depth, CAM, np.eye(4))
    b = depth_to_cloud(depth * 0.9, CAM, np.eye(4), out=a)
    assert b.points is a.points
    ref = depth_to_cloud_reference(depth * 0.9, CAM, np.eye(4))
    np.testing.assert_array_equal(b.status, ref.status)


@pytest.mark.parametrize("bad", [
    lambda: depth_to_cloud(np.zeros((47, 64), np.uint16), CAM, np.eye(4)),
    lambda: depth_to_cloud(np.zeros((48, 64), np.int32), CAM, np.eye(4)),
    lambda: depth_to_cloud(np.zeros((48, 64, 1), np.uint16), CAM, np.eye(4)),
    lambda: depth_to_cloud(np.zeros((48, 64), np.uint16), CAM, np.eye(3)),
    lambda: depth_to_cloud(np.zeros((48, 64), np.uint16), CAM, 2 * np.eye(4)),
    lambda: depth_to_cloud(np.zeros((48, 64), np.uint16), CAM, np.eye(4), min_range=5.0),
])
def test_bad_input_raises_input_error(bad) -> None:
    with pytest.raises(SensingError) as exc:
        bad()
    assert isinstance(exc.value, InputError)


def test_region_of_interest_flags_points_outside_a_ball() -> None:
    from hri_tools.sensing import VALID_OUTSIDE_ROI

    rng = np.random.default_rng(4)
    T = _pose(rng)
    depth = rng.uniform(0.2, 4.5, size=(48, 64))
    plain = depth_to_cloud(depth, CAM, T)
    centre = plain.points[plain.valid][100] + 0.3
    c = depth_to_cloud(depth, CAM, T, roi=(centre, 1.2))
    np.testing.assert_array_equal(c.points, plain.points)
    ok = plain.valid
    d = c.points - centre
    outside = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2] >= 1.44
    np.testing.assert_array_equal(c.status == VALID_OUTSIDE_ROI, ok & outside)
    np.testing.assert_array_equal(c.valid, ok)
    assert 0 < (ok & outside).sum() < ok.sum()
    assert c.roi is not None and c.roi[1] == 1.2
    with pytest.raises(SensingError):
        depth_to_cloud(depth, CAM, T, roi=(np.full(3, np.nan), 1.0))
