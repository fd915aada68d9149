"""Camera-frame target positions: the area model (4.4)-(4.5), the exact silhouette and the
depth-image model, against ray-cast spheres."""

from __future__ import annotations

import numpy as np
import pytest
from calib_synthetic import DEPTH, RADIUS, RGB, render_depth, render_rgb

from hri_tools.calibration import (
    AreaReference,
    depth_from_area,
    detect_target,
    reference_from_radius,
    sphere_image,
    t_cd_from_offset,
    target_from_area,
    target_from_area_exact,
    target_from_depth,
)

CENTRES = np.array([[0.0, 0.0, 2.0], [0.5, 0.3, 1.5], [-0.6, -0.4, 2.5], [0.1, -0.2, 1.0],
                    [0.3, 0.2, 3.5]])


def test_area_law_4_4():
    ref = AreaReference(100.0, 1.0)
    # a ∝ z⁻²: four times the area is half the depth; the reference maps to itself
    assert depth_from_area([400.0, 100.0, 25.0], ref) == pytest.approx([0.5, 1.0, 2.0])


def test_reference_from_radius_is_the_small_sphere_area():
    for z0 in (0.5, 1.0, 3.0):
        ref = reference_from_radius(RGB, RADIUS, z0)
        # same law whatever z0: z = r (π fx fy / a)^½
        assert depth_from_area(ref.area_px * 4.0, ref) == pytest.approx(z0 / 2.0)
        assert ref.area_px * z0**2 == pytest.approx(np.pi * RGB.fx * RGB.fy * RADIUS**2)


def test_sphere_image_matches_rendering():
    for c in CENTRES[:4]:
        uv, area = sphere_image(RGB, c, RADIUS)
        img = render_rgb(c)
        vv, uu = np.nonzero(img[..., 0] == 200)
        # pixel counting converges on the exact ellipse within pixel noise
        assert abs(len(uu) - area[0]) < 0.05 * area[0] + 4
        assert abs(uu.mean() - uv[0, 0]) < 0.2 and abs(vv.mean() - uv[0, 1]) < 0.2


def test_exact_inversion_recovers_the_centre():
    uv, area = sphere_image(RGB, CENTRES, RADIUS)
    p = target_from_area_exact(RGB, uv[:, 0], uv[:, 1], area, RADIUS)
    assert np.abs(p - CENTRES).max() < 1e-9


def test_printed_area_model_is_biased_off_axis_but_exact_on_axis_for_small_targets():
    uv, area = sphere_image(RGB, CENTRES, RADIUS)
    p = target_from_area(RGB, uv[:, 0], uv[:, 1], area, reference_from_radius(RGB, RADIUS))
    on_axis = np.abs(p[0] - CENTRES[0])
    assert on_axis[2] < RADIUS**2 / CENTRES[0, 2]  # only the r²/2z term
    # (4.4) ignores area ∝ 1/cosθ: the off-axis depth is short by ~ (1 − √cosθ)
    cos_t = CENTRES[1, 2] / np.linalg.norm(CENTRES[1])
    assert p[1, 2] / CENTRES[1, 2] == pytest.approx(np.sqrt(cos_t), rel=2e-3)


@pytest.mark.parametrize("k", range(len(CENTRES)))
def test_depth_model_recovers_the_centre(k, rng):
    c = CENTRES[k]
    T_cd = t_cd_from_offset([0.025, 0.0, 0.0])
    det = detect_target(render_rgb(c))
    assert det.ok
    c_d = c - T_cd[:3, 3]  # depth frame: p_d = T_cd⁻¹ p_c (no rotation)
    for sigma in (0.0, 0.006):
        fix = target_from_depth(render_depth(c_d, sigma=sigma, rng=rng), DEPTH, RGB, T_cd,
                                det.u, det.v, det.area, RADIUS)
        assert fix.ok, fix.reason
        err = fix.p_cam - c
        # range from ~20-270 depth pixels: ≤ 2 mm; lateral from the RGB centroid
        d_hat = c / np.linalg.norm(c)
        assert abs(err @ d_hat) < 2e-3
        assert np.linalg.norm(err - (err @ d_hat) * d_hat) < 0.2 * np.linalg.norm(c) / RGB.fx
        assert fix.range_sigma > 0


def test_an_area_guess_from_many_detections_gives_the_same_fix(rng):
    """``area_guess`` (what the log reader computes for every frame at once) is the
    centre the fit would compute from the detection alone: the same fix, to the bit."""
    T_cd = t_cd_from_offset([0.025, 0.0, 0.0])
    dets = [detect_target(render_rgb(c)) for c in CENTRES]
    guesses = target_from_area_exact(RGB, [d.u for d in dets], [d.v for d in dets],
                                     [d.area for d in dets], RADIUS)
    for c, det, guess in zip(CENTRES, dets, guesses, strict=True):
        depth = render_depth(c - T_cd[:3, 3], sigma=0.004, rng=rng)
        alone = target_from_depth(depth, DEPTH, RGB, T_cd, det.u, det.v, det.area, RADIUS)
        given = target_from_depth(depth, DEPTH, RGB, T_cd, det.u, det.v, det.area, RADIUS,
                                  area_guess=guess)
        assert alone.ok, alone.reason
        assert (given.reason, given.n_pixels, given.range_sigma) == \
            (alone.reason, alone.n_pixels, alone.range_sigma)
        assert given.p_cam.tobytes() == alone.p_cam.tobytes()


def test_depth_model_maps_through_a_general_t_cd():
    from hri_tools.geometry.transforms import euler_zyx_to_matrix, homogeneous

    T_cd = homogeneous(euler_zyx_to_matrix([0.03, -0.05, 0.02]), [0.025, 0.004, -0.003])
    for c in CENTRES[:4]:
        det = detect_target(render_rgb(c))
        c_d = T_cd[:3, :3].T @ (c - T_cd[:3, 3])  # p_d = T_cd⁻¹ p_c
        fix = target_from_depth(render_depth(c_d), DEPTH, RGB, T_cd, det.u, det.v, det.area,
                                RADIUS)
        assert fix.ok and np.linalg.norm(fix.p_cam - c) < 2e-3
        # a wrong T_cd looks beside the target: rejected or still close, never the wall
        wrong = target_from_depth(render_depth(c_d), DEPTH, RGB, np.eye(4), det.u, det.v,
                                  det.area, RADIUS)
        assert wrong.reason == "depth_mismatch" or np.linalg.norm(wrong.p_cam - c) < 0.01


def test_depth_model_rejections():
    c = CENTRES[0]
    det = detect_target(render_rgb(c))
    T_cd = t_cd_from_offset()
    empty = np.zeros((DEPTH.height, DEPTH.width))
    fix = target_from_depth(empty, DEPTH, RGB, T_cd, det.u, det.v, det.area, RADIUS)
    assert fix.reason == "no_depth" and not fix.ok and np.all(np.isnan(fix.p_cam))
    wall = np.full((DEPTH.height, DEPTH.width), 3.8)  # the target is missing in depth
    fix = target_from_depth(wall, DEPTH, RGB, T_cd, det.u, det.v, det.area, RADIUS)
    assert fix.reason == "depth_mismatch"
    off = target_from_depth(empty, DEPTH, RGB, T_cd, 1.0, 1.0, det.area, RADIUS)
    assert off.reason == "outside_depth_image"


def test_the_fits_median_is_numpys_to_the_bit():
    """The depth fit's median (``depth_models._median``) gives ``np.median``'s float on
    odd and even lengths, repeated values and NaN, on seeded draws."""
    from hri_tools.calibration.depth_models import _median

    rng = np.random.default_rng(7)
    for n in (1, 2, 3, 4, 5, 50, 51, 400, 401):
        for x in (rng.normal(size=n), rng.integers(0, 3, size=n).astype(float) * 0.1,
                  rng.normal(size=n) * 1e-3 + 2.7):
            assert _median(x) == float(np.median(x)), n
            assert np.float64(_median(x)).tobytes() == np.median(x).tobytes(), n
    x = rng.normal(size=9)
    x[4] = np.nan
    assert np.isnan(_median(x)) and np.isnan(np.median(x))
