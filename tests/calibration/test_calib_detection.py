"""Target detection on synthetic images with an exactly ray-cast sphere."""

from __future__ import annotations

import numpy as np
import pytest
from calib_synthetic import RADIUS, RGB, render_rgb

from hri_tools.calibration import detect_target, rejection_counts, sphere_image
from hri_tools.calibration.detection import REASONS, DetectorParams, detect_all
from hri_tools.calibration.errors import DetectionError


@pytest.mark.parametrize("centre", [[0.0, 0.0, 2.0], [0.5, 0.3, 1.5], [-0.4, -0.3, 1.2],
                                    [0.2, 0.1, 1.0]])
def test_centroid_and_area_match_the_exact_silhouette(centre):
    det = detect_target(render_rgb(np.array(centre)))
    assert det.ok, det.reason
    uv, area = sphere_image(RGB, centre, RADIUS)
    # pixel sampling: centroid within a fraction of a pixel, area within a few %
    assert np.hypot(det.u - uv[0, 0], det.v - uv[0, 1]) < 0.2
    assert abs(det.area - area[0]) / area[0] < 0.06
    assert det.axis_ratio > 0.85


def test_partly_out_of_view_is_rejected_with_reason():
    # centre projects 3 px inside the right border: part of the disc is cut off
    z = 1.5
    x = (RGB.width - 1 - 3 - RGB.cx) * z / RGB.fx
    det = detect_target(render_rgb(np.array([x, 0.0, z])))
    assert det.reason == "partly_out_of_view"
    assert not det.ok


@pytest.mark.parametrize("cut", [0.3, 0.5, 0.7])
def test_occluded_disc_is_rejected(cut):
    c = np.array([0.2, 0.1, 1.0])
    uv, area = sphere_image(RGB, c, RADIUS)
    rho = np.sqrt(area[0] / np.pi)
    edge = uv[0, 0] + rho * (1 - 2 * cut)  # hide everything right of this column
    det = detect_target(render_rgb(c, hide=lambda u, v: u > edge))
    assert det.reason == "occluded"


def test_not_found_too_small_and_ambiguous():
    blank = np.full((240, 320, 3), 90, dtype=np.uint8)
    assert detect_target(blank).reason == "not_found"
    tiny = blank.copy()
    tiny[100:102, 100:103] = (220, 0, 0)
    assert detect_target(tiny).reason == "too_small"
    two = render_rgb(np.array([-0.3, 0.0, 1.2]))
    other = render_rgb(np.array([0.3, 0.0, 1.2]))
    red = other[..., 0] == 200
    two[red] = other[red]
    assert detect_target(two).reason == "ambiguous"


def test_colour_thresholds_ignore_grey_and_orange():
    img = render_rgb(np.array([0.0, 0.0, 1.5]), colour=(200, 180, 40))  # orange-yellow
    assert detect_target(img).reason == "not_found"
    assert detect_target(img, DetectorParams(min_margin=10)).ok


def test_counts_and_bad_image_shape():
    imgs = [render_rgb(np.array([0.0, 0.0, 1.5])), np.zeros((240, 320, 3), np.uint8)]
    dets = detect_all(imgs)
    assert [d.ok for d in dets] == [True, False]
    assert rejection_counts(dets) == {"not_found": 1}
    assert set(rejection_counts(dets)) <= set(REASONS)
    with pytest.raises(DetectionError, match="shape"):
        detect_target(np.zeros((240, 320)))
