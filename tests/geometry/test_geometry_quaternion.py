"""Unit quaternions (Appendix B) and the orientation error (3.17)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hri_tools.geometry import quaternion as quat


def _random_quats(rng, n=500):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_to_matrix_matches_scipy(rng):
    for q in _random_quats(rng):
        R_ref = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
        np.testing.assert_allclose(quat.to_matrix(q), R_ref, atol=1e-12)


def test_round_trip_matrix_quaternion_matrix(rng):
    for q in _random_quats(rng):
        R = quat.to_matrix(q)
        q2 = quat.from_matrix(R)
        assert q2[0] >= 0.0
        np.testing.assert_allclose(quat.to_matrix(q2), R, atol=1e-12)
        np.testing.assert_allclose(q2, q if q[0] >= 0 else -q, atol=1e-12)


def test_round_trip_near_half_turn():
    """(B.5)-(B.6) as printed lose digits here; the implementation must not."""
    for axis in np.eye(3):
        for angle in (np.pi, np.pi - 1e-9, np.pi - 1e-5):
            q = quat.from_axis_angle(axis + 1e-3, angle)
            q2 = quat.from_matrix(quat.to_matrix(q))
            np.testing.assert_allclose(q2, q if q[0] >= 0 else -q, atol=1e-12)


def test_product_is_matrix_product(rng):
    qs = _random_quats(rng)
    for a, b in itertools.pairwise(qs):
        np.testing.assert_allclose(quat.to_matrix(quat.product(a, b)),
                                   quat.to_matrix(a) @ quat.to_matrix(b), atol=1e-12)


def test_inverse_gives_identity(rng):
    for q in _random_quats(rng, 50):
        np.testing.assert_allclose(quat.product(q, quat.inverse(q)), [1, 0, 0, 0], atol=1e-12)


def test_axis_angle_b1():
    q = quat.from_axis_angle([0, 0, 2.0], np.pi / 2)
    np.testing.assert_allclose(q, [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])


def test_orientation_error_zero_iff_aligned(rng):
    for q in _random_quats(rng, 100):
        assert np.allclose(quat.orientation_error(q, q), 0.0, atol=1e-15)
        assert np.allclose(quat.orientation_error(q, -q), 0.0, atol=1e-15)
        other = quat.product(q, quat.from_axis_angle(rng.normal(size=3), 0.3))
        assert np.linalg.norm(quat.orientation_error(q, other)) > 0.1


def test_orientation_error_double_cover(rng):
    for qd, q in zip(_random_quats(rng, 200), _random_quats(rng, 200), strict=True):
        e = quat.orientation_error(qd, q)
        np.testing.assert_allclose(quat.orientation_error(qd, -q), e, atol=1e-15)
        np.testing.assert_allclose(quat.orientation_error(-qd, q), e, atol=1e-15)
        # it is the vector part of q_d * q^-1 with e_qs >= 0 (3.17)
        eq = quat.product(qd, quat.inverse(q))
        eq = eq if eq[0] >= 0 else -eq
        np.testing.assert_allclose(e, eq[1:], atol=1e-12)
        # and its norm is sin(angle / 2)
        assert np.linalg.norm(e) == pytest.approx(np.sin(quat.angle_between(qd, q) / 2))


def test_orientation_error_direction_is_the_rotation_axis():
    qd = quat.from_axis_angle([0, 0, 1], 0.4)
    e = quat.orientation_error(qd, [1, 0, 0, 0])
    np.testing.assert_allclose(e, [0, 0, np.sin(0.2)], atol=1e-15)


def test_from_matrices_is_from_matrix_bit_for_bit_on_every_branch(rng):
    """Each of the four Shepperd branches (and ties, NaN, the 4x4 block, any stack shape):
    row k of from_matrices is from_matrix of matrix k, byte for byte."""
    Rs = [quat.to_matrix(q) for q in _random_quats(rng, 200)]
    Rs += [np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1]),
           np.diag([-1.0, -1, -1]), np.zeros((3, 3)), np.full((3, 3), np.nan)]
    for axis in np.eye(3):  # near half turns: branches 1..3 win by a hair
        Rs += [quat.to_matrix(quat.from_axis_angle(axis + 1e-3, a))
               for a in (np.pi, np.pi - 1e-9, np.pi - 1e-5)]
    Rs.append(np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]))  # t = 2 r11 - t: first wins
    Rs.append(np.diag([1.0, 1.0, -1.0]))  # three-way tie (not a rotation)
    nan_diag = np.eye(3)
    nan_diag[1, 1] = np.nan  # NaN never chosen as the largest
    Rs.append(nan_diag)
    R = np.array(Rs)
    want = np.array([quat.from_matrix(r) for r in R])
    got = quat.from_matrices(R)
    assert got.shape == (len(R), 4)
    assert got.tobytes() == want.tobytes()
    T = np.tile(np.eye(4), (len(R), 1, 1))
    T[:, :3, :3] = R
    assert quat.from_matrices(T[:, :3, :3].reshape(-1, 1, 3, 3)).reshape(-1, 4).tobytes() == \
        want.tobytes()
    # every branch was exercised: the largest component is each of s, x, y, z somewhere
    finite = np.isfinite(want).all(axis=1)
    assert set(np.argmax(np.abs(want[finite]), axis=1)) == {0, 1, 2, 3}
