"""Observations from calibration logs: the fixture against its ground truth, joint
interpolation, rejections counted, logged detections, wrong detections."""

from __future__ import annotations

import numpy as np
import pytest
from calib_logs import FIXTURE, derive, detections_log, image_stamps

from hri_tools.calibration import (
    LogOptions,
    compare,
    detect_target,
    observations_from_log,
    pose_error,
    solve,
    sphere_image,
)
from hri_tools.logs import LogReader
from hri_tools.logs import schemas as sch
from hri_tools.robot import load_robot

ROBOT = load_robot()
LINK = "arm_left_target"


@pytest.fixture(scope="module")
def fixture_obs():
    return observations_from_log(FIXTURE, ROBOT)


def _truth_and_cameras():
    with LogReader(FIXTURE) as r:
        T_bc = r.poses(sch.GT_RGB_CAMERA_POSE_TOPIC).poses[0]
        cam = r.image_camera(sch.RGB_TOPIC).camera
        traj = r.joint_states()
    return T_bc, cam, traj


def test_fixture_default_meets_the_acceptance_figures(fixture_obs):
    lo = fixture_obs
    assert lo.kind == "images" and lo.depth_from == "depth" and lo.t_cd_source == "/tf_static"
    assert lo.truth is not None and lo.truth.source == sch.GT_RGB_CAMERA_POSE_TOPIC
    assert lo.frames == len(image_stamps()) and lo.usable >= 0.9 * lo.frames
    sol = solve(lo.observations)  # default: robust
    dp, dr = pose_error(sol.T, lo.truth.T_bc)
    assert dp <= 0.005 and np.degrees(dr) <= 0.3
    rows = compare({"depth": lo.observations, "area-exact": lo.area_observations("exact")},
                   lo.truth.T_bc, lo.T_cd)
    assert [(r.model, r.solver) for r in rows] == [
        ("depth", "robust"), ("depth", "closed-form"), ("depth", "newton"),
        ("area-exact", "robust"), ("area-exact", "closed-form"), ("area-exact", "newton")]
    assert rows[0].position_mm == pytest.approx(1000 * dp)
    assert all(np.isfinite(r.position_mm) and np.isfinite(r.rotation_deg) for r in rows)


def test_depth_positions_match_the_truth_frame_by_frame(fixture_obs):
    """Independent reference: the true T_bc maps p_b into the camera; the depth-image
    centre must agree to a few mm, its bearing to a fraction of a pixel."""
    obs = fixture_obs.observations
    T_bc = fixture_obs.truth.T_bc
    true_pc = (obs.p_base - T_bc[:3, 3]) @ T_bc[:3, :3]
    err = np.linalg.norm(obs.p_cam - true_pc, axis=1)
    assert np.median(err) < 0.004 and np.max(err) < 0.008
    b = obs.p_cam / np.linalg.norm(obs.p_cam, axis=1, keepdims=True)
    bt = true_pc / np.linalg.norm(true_pc, axis=1, keepdims=True)
    assert np.degrees(np.max(np.arccos(np.clip(np.sum(b * bt, 1), -1, 1)))) < 0.1


def test_joint_states_are_interpolated_to_the_image_stamps(fixture_obs):
    """The detected centroid is where the true camera sees FK of the joint state
    interpolated to the image stamp; the nearest joint sample is visibly worse while the
    arm moves (up to 1.4 m/s here)."""
    T_bc, cam, traj = _truth_and_cameras()
    obs = fixture_obs.observations
    uv_true, _ = sphere_image(cam, (obs.p_base - T_bc[:3, 3]) @ T_bc[:3, :3], 0.04)
    err = np.linalg.norm(obs.pixels[:, :2] - uv_true, axis=1)
    assert np.median(err) < 0.15 and np.max(err) < 0.35
    # nearest sample instead of interpolation (images are 2 or 4 ms off the 100 Hz samples)
    stamps = np.round(obs.stamps * 1e9).astype(np.int64)
    k = np.abs(traj.stamps_ns[None, :] - stamps[:, None]).argmin(axis=1)
    cols = [traj.names.index(n) for n in ROBOT.joint_names]
    pb_near = np.array([ROBOT.link_poses(traj.position[i, cols])[LINK][:3, 3] for i in k])
    uv_near, _ = sphere_image(cam, (pb_near - T_bc[:3, 3]) @ T_bc[:3, :3], 0.04)
    err_near = np.linalg.norm(obs.pixels[:, :2] - uv_near, axis=1)
    moving = np.linalg.norm(pb_near - obs.p_base, axis=1) > 1e-3
    assert moving.sum() > 30
    rms, rms_near = (float(np.sqrt(np.mean(e[moving] ** 2))) for e in (err, err_near))
    assert rms < 0.15 and rms_near > 2.5 * rms


def test_rejections_are_counted(tmp_path):
    """Frames without joint states or without a depth image are rejected and counted
    (on the images of 0-3 s and of 4-6 s, which hold both kinds and usable frames)."""
    S = 1_000_000_000
    stamps = image_stamps()
    kept = stamps[stamps < 3 * S]
    no_depth = set(stamps[(stamps >= 1 * S) & (stamps < 2 * S)].tolist())
    src = derive(tmp_path / "gaps.mcap",
                 keep_image=lambda t, s: s < 3 * S and not (t == sch.DEPTH_TOPIC
                                                            and s in no_depth))
    lo = observations_from_log(src, ROBOT, LogOptions(depth_sync_ns=1_000_000))
    assert lo.frames == len(kept)
    assert lo.rejections == {"no_depth_frame": len(no_depth)}
    assert lo.usable == len(kept) - len(no_depth)
    # joint states shifted by 5 s: frames before 5 s have none
    kept2 = stamps[(stamps >= 4 * S) & (stamps < 6 * S)]
    src2 = derive(tmp_path / "late.mcap", joint_shift_ns=5 * S,
                  keep_image=lambda t, s: 4 * S <= s < 6 * S)
    lo2 = observations_from_log(src2, ROBOT, LogOptions(depth_from="area"))
    late = int(np.sum(kept2 < 5 * S - 20_000_000))
    assert 0 < late < len(kept2) and lo2.frames == len(kept2)
    assert lo2.rejections == {"no_joint_state": late}
    assert lo2.depth_from == "area"


def test_logged_detections_with_positions(tmp_path):
    path, n_invalid, _, T_bc = detections_log(tmp_path)
    lo = observations_from_log(path, ROBOT)
    assert lo.kind == "detections" and lo.depth_from == "position"
    assert lo.rejections == {"occluded": n_invalid}
    assert lo.rgb_camera_source == sch.RGB_INFO_TOPIC
    sol = solve(lo.observations, "closed-form")
    dp, dr = pose_error(sol.T, T_bc)
    assert dp < 0.006 and np.degrees(dr) < 0.25
    # the same detections by the area model (u, v, area)
    lo_a = observations_from_log(path, ROBOT, LogOptions(depth_from="area"))
    assert lo_a.depth_from == "area" and not lo.has_areas and lo_a.has_areas
    n_no_area = lo_a.rejections.pop("no_area")
    assert lo_a.rejections == {"occluded": n_invalid}
    assert n_no_area > 20 and lo_a.usable == lo.usable - n_no_area


def test_wrong_logged_detections_robust_within_1cm(tmp_path):
    path, _, n_wrong, T_bc = detections_log(tmp_path, wrong_fraction=0.2)
    lo = observations_from_log(path, ROBOT)
    assert n_wrong >= 0.15 * lo.usable
    errs = {}
    for name in ("robust", "closed-form", "newton"):
        sol = solve(lo.observations, name)
        dp, dr = pose_error(sol.T, T_bc)
        errs[name] = (dp, np.degrees(dr), int((~sol.inliers).sum()))
    assert errs["robust"][0] <= 0.01 and errs["robust"][1] <= 0.5
    assert errs["robust"][2] >= n_wrong * 0.9
    assert errs["closed-form"][0] > 0.02 and errs["newton"][0] > 0.02


def test_images_preferred_unless_detections_asked_for(tmp_path):
    """A log with both RGB images and detections (its first 40 frames: the images of the
    detected frames only)."""
    with LogReader(FIXTURE) as r:
        dets = [(f.stamp_ns, detect_target(f.array)) for f, _ in
                zip(r.images(sch.RGB_TOPIC), range(40), strict=False)]
    detected = {int(s) for s, _ in dets}

    def extra(w):
        for k, (s, d) in enumerate(dets):
            u = d.u + (25.0 if k % 4 == 0 else 0.0)  # every 4th off the target
            w.write_target_observation(int(s), u, d.v, d.area)

    def first_40(topic: str, stamp: int) -> bool:
        return stamp in detected

    path = derive(tmp_path / "both.mcap", extra=extra, keep_image=first_40)
    images = observations_from_log(path, ROBOT)
    assert images.kind == "images" and images.frames == 40
    lo = observations_from_log(path, ROBOT, LogOptions(use_detections=True))
    assert lo.kind == "detections" and lo.frames == 40
    assert lo.depth_from == "depth"  # no logged positions, a depth image is logged
    # the depth image is not where the shifted detections say the target is
    assert lo.usable == 30 and sum(lo.rejections.values()) == 10
    assert set(lo.rejections) <= {"depth_mismatch", "no_depth"}
    with pytest.raises(Exception, match="no detections topic"):
        observations_from_log(derive(tmp_path / "none.mcap", keep_image=first_40), ROBOT,
                              LogOptions(use_detections=True))
