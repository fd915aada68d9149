"""Transforms and point-segment distance (3.44)-(3.46)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from hri_tools.geometry import (
    PinholeCamera,
    closest_point_on_segment,
    euler_zyx_to_matrix,
    homogeneous,
    invert,
    matrix_to_euler_zyx,
    rpy_to_matrix,
    transform_points,
)


def test_rpy_matches_scipy_extrinsic_xyz(rng):
    for rpy in rng.uniform(-3, 3, size=(100, 3)):
        np.testing.assert_allclose(rpy_to_matrix(rpy),
                                   Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-12)


def test_euler_zyx_round_trip(rng):
    for phi in rng.uniform([-3, -1.5, -3], [3, 1.5, 3], size=(100, 3)):
        np.testing.assert_allclose(matrix_to_euler_zyx(euler_zyx_to_matrix(phi)), phi,
                                   atol=1e-9)


def test_invert_and_transform(rng):
    T = homogeneous(rpy_to_matrix(rng.normal(size=3)), rng.normal(size=3))
    np.testing.assert_allclose(invert(T) @ T, np.eye(4), atol=1e-12)
    P = rng.normal(size=(10, 3))
    np.testing.assert_allclose(transform_points(invert(T), transform_points(T, P)), P,
                               atol=1e-12)


def test_segment_distance_against_dense_sampling(rng):
    p1, p2 = rng.normal(size=3), rng.normal(size=3)
    P = rng.normal(size=(200, 3)) * 2
    closest, eta = closest_point_on_segment(p1, p2, P)
    samples = p1 + np.linspace(0, 1, 20001)[:, None] * (p2 - p1)
    brute = np.linalg.norm(P[:, None, :] - samples[None], axis=2).min(axis=1)
    np.testing.assert_allclose(eta, brute, atol=1e-4)
    np.testing.assert_allclose(np.linalg.norm(P - closest, axis=1), eta)


def test_segment_interior_is_cross_product_form(rng):
    """For 0 < λ < 1, η = ‖(p_o − p_1) × (p_o − p_2)‖ / ‖p_2 − p_1‖ (3.46)."""
    p1, p2 = np.zeros(3), np.array([1.0, 0, 0])
    P = np.column_stack([rng.uniform(0.01, 0.99, 50), rng.normal(size=(50, 2))])
    _, eta = closest_point_on_segment(p1, p2, P)
    cross = np.linalg.norm(np.cross(P - p1, P - p2), axis=1) / np.linalg.norm(p2 - p1)
    np.testing.assert_allclose(eta, cross, atol=1e-12)


def test_camera_projection_round_trip(rng):
    cam = PinholeCamera(320, 240, 287.9, 287.9, 157.25, 117.75)
    P = np.column_stack([rng.uniform(-1, 1, 50), rng.uniform(-1, 1, 50), rng.uniform(0.5, 4, 50)])
    uv = cam.project(P)
    np.testing.assert_allclose(cam.back_project(uv[:, 0], uv[:, 1], P[:, 2]), P, atol=1e-12)
    half = cam.scaled(160, 120)
    assert half.fx == cam.fx / 2 and half.cx == cam.cx / 2
