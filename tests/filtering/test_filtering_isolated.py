"""Isolated obstacle points (hri_tools.filtering.obstacles.isolated) against a brute
force count, and the defaults against the Kinect noise model."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.config import Config
from hri_tools.filtering import labels as lab
from hri_tools.filtering.obstacles import (
    MIN_NEIGHBOURS,
    NEIGHBOUR_RADIUS,
    drop_isolated,
    drop_isolated_labels,
    isolated,
    neighbour_counts,
)
from hri_tools.sensing.noise import axial_sigma


@pytest.mark.parametrize("n", [0, 1, 2, 50, 700])
def test_neighbour_counts_equal_brute_force(n, rng) -> None:
    P = rng.uniform(-0.3, 0.3, (n, 3)) * [1.0, 1.0, 0.2]
    d = np.linalg.norm(P[:, None] - P[None], axis=2)
    want = (d <= 0.05).sum(axis=1) - 1
    np.testing.assert_array_equal(neighbour_counts(P, 0.05, 10_000), want)
    np.testing.assert_array_equal(neighbour_counts(P, 0.05, 4), np.minimum(want, 4))
    np.testing.assert_array_equal(isolated(P, 0.05, 4), want < 4)


def test_a_single_pixel_goes_a_surface_stays() -> None:
    """Surfaces seen at the farthest range (4 m, 320×240: pitch 4/287.9 m) with the
    axial noise σ_z(4 m), 200 draws: a one-pixel-wide line loses < 1% of its points
    (the worst case), a 3-pixel strip < 0.1%; single pixels and pairs go."""
    pitch = 4.0 / Config().sensor.depth.fx
    k = np.arange(40) * pitch
    lost_line = lost_strip = 0
    for seed in range(200):
        rng = np.random.default_rng(seed)
        line = np.stack([np.zeros(40), k, 4.0 + rng.normal(0, axial_sigma(4.0), 40)], 1)
        g = np.stack(np.meshgrid(np.arange(3) * pitch, k), -1).reshape(-1, 2)
        strip = np.stack([g[:, 0], g[:, 1],
                          4.0 + rng.normal(0, axial_sigma(4.0), len(g))], 1)
        lost_line += int(isolated(line).sum())
        lost_strip += int(isolated(strip).sum())
    assert lost_line < 0.01 * 200 * 40 and lost_strip < 0.001 * 200 * 120
    stray = np.array([[1.0, 0.0, 3.0], [0.0, 1.0, 2.0], [0.0, 1.01, 2.0]])
    P = np.concatenate([np.stack([np.zeros(40), k, np.full(40, 4.0)], 1), stray])
    kept = drop_isolated(P)
    assert kept.rejected == 3
    np.testing.assert_array_equal(kept.points, P[:40])
    f = Config().filter
    assert (f.neighbour_radius, f.min_neighbours) == (NEIGHBOUR_RADIUS, MIN_NEIGHBOURS)


def test_zero_neighbours_keeps_everything_and_radius_must_be_positive() -> None:
    P = np.array([[0.0, 0.0, 1.0]])
    assert not isolated(P, 0.05, 0).any()
    with pytest.raises(ValueError, match="radius"):
        isolated(P, 0.0, 3)


def test_labels_of_isolated_pixels_become_background(rng) -> None:
    h, w = 4, 5
    cloud = rng.uniform(-1, 1, (h, w, 3))
    cloud[0, :3] = [[0.0, 0.0, 1.0], [0.01, 0.0, 1.0], [0.0, 0.01, 1.0]]
    cloud[1, 0] = [0.01, 0.01, 1.0]
    labels = np.full((h, w), lab.OUT_OF_RANGE, dtype=np.uint16)
    labels[0, :3] = lab.KEPT  # four close points: each has 3 neighbours
    labels[1, 0] = lab.KEPT
    labels[3, 4] = lab.KEPT  # alone
    assert drop_isolated_labels(labels, cloud) == 1
    assert labels[3, 4] == lab.OUT_OF_REACH
    assert (labels == lab.KEPT).sum() == 4
