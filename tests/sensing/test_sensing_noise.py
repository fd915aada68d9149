"""The Kinect noise model: σ_z(z), disparity quantisation, gating, determinism."""

from __future__ import annotations

import numpy as np

from hri_tools.sensing import (
    apply_noise,
    axial_sigma,
    gate_range,
    lateral_jitter,
    quantize_depth,
    to_millimetres,
)


def test_axial_sigma_formula() -> None:
    np.testing.assert_allclose(axial_sigma([0.4, 2.4, 4.0]),
                               [0.0012, 0.0012 + 0.0019 * 4.0, 0.0012 + 0.0019 * 3.6**2])
    np.testing.assert_allclose(axial_sigma(1.0, a=0.0, b=1.0), 0.36)


def test_quantisation_step_is_k_z_squared() -> None:
    z = np.linspace(0.5, 4.0, 200_000)
    q = quantize_depth(z)
    levels = np.unique(q)
    steps = np.diff(levels)
    mid = levels[:-1]
    np.testing.assert_allclose(steps, 2.85e-3 * mid**2, rtol=0.02)
    np.testing.assert_array_equal(quantize_depth(q), q)  # idempotent
    assert np.all(np.abs(q - z) <= 0.5 * 2.85e-3 * z**2 * 1.02)
    np.testing.assert_array_equal(quantize_depth([0.0, np.nan, -1.0]), [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(quantize_depth(z, k=0.0), z)


def test_gate_range() -> None:
    np.testing.assert_array_equal(gate_range([0.39, 0.4, 4.0, 4.01, np.inf]),
                                  [0.0, 0.4, 4.0, 0.0, 0.0])


def test_apply_noise_statistics_and_determinism() -> None:
    depth = np.full((200, 200), 2.0)
    depth[:10] = 0.0
    a = apply_noise(depth, np.random.default_rng(7), k=0.0)
    b = apply_noise(depth, np.random.default_rng(7), k=0.0)
    np.testing.assert_array_equal(a, b)
    assert np.all(a[:10] == 0.0)
    sigma = float(axial_sigma(2.0))
    assert abs(a[10:].std() - sigma) < 0.05 * sigma
    assert abs(a[10:].mean() - 2.0) < 0.1 * sigma
    c = apply_noise(depth, np.random.default_rng(8))
    assert not np.array_equal(a, c)
    # quantised: only a handful of distinct levels near 2 m
    assert len(np.unique(c[10:])) < 20


def test_apply_noise_gates_out_of_range() -> None:
    depth = np.array([[0.2, 0.5, 3.9, 6.0]])
    out = apply_noise(depth, np.random.default_rng(0), a=0.0, b=0.0)
    assert out[0, 0] == 0.0 and out[0, 3] == 0.0
    assert out[0, 1] > 0 and out[0, 2] > 0


def test_lateral_jitter_picks_neighbours() -> None:
    rng = np.random.default_rng(1)
    depth = rng.random((50, 60))
    np.testing.assert_array_equal(lateral_jitter(depth, rng, 0.0), depth)
    j = lateral_jitter(depth, rng, 0.8)
    assert np.isin(j, depth).all()
    assert 0.2 < np.mean(j != depth) < 0.95


def test_to_millimetres() -> None:
    mm = to_millimetres(np.array([[0.0, 1.2344, np.nan, 70.0]]))
    assert mm.dtype == np.uint16
    np.testing.assert_array_equal(mm, [[0, 1234, 0, 65535]])
