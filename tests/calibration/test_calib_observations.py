"""Observations from CSV/JSON: joint angles or base positions, detections or camera points."""

from __future__ import annotations

import json

import numpy as np
import pytest
from calib_synthetic import RADIUS, RGB

from hri_tools.calibration import (
    ObservationError,
    Observations,
    load_observations,
    sphere_image,
)
from hri_tools.calibration.kinematics import moving_joints
from hri_tools.calibration.observations import save_observations_csv

LINK = "arm_left_target"


def _joint_rows(robot, rng, n=6):
    chain = robot.chain("arm_left")
    q8 = rng.uniform(0.5 * chain.lower, 0.5 * chain.upper, size=(n, chain.n))
    truth = np.array([chain.link_pose(q, LINK)[:3, 3] for q in q8])
    return chain.joint_names, q8, truth


def test_moving_joints_are_waist_and_left_arm(robot):
    names = moving_joints(robot, LINK)
    assert names == robot.chain("arm_left").joint_names
    assert len(names) == 8


def test_csv_joints_and_detections(tmp_path, robot, rng):
    names, q8, truth = _joint_rows(robot, rng)
    p_c = rng.uniform([-0.5, -0.4, 1.2], [0.5, 0.4, 2.5], size=(len(q8), 3))
    uv, area = sphere_image(RGB, p_c, RADIUS)
    lines = ["# a comment line", ",".join([*names, "u", "v", "area", "stamp", "label"])]
    for i in range(len(q8)):
        vals = [*(repr(float(x)) for x in q8[i]), repr(float(uv[i, 0])), repr(float(uv[i, 1])),
                repr(float(area[i])),
                str(0.5 * i), f"f{i}"]
        lines.append(",".join(vals))
    path = tmp_path / "obs.csv"
    path.write_text("\n".join(lines) + "\n")
    obs = load_observations(path, robot=robot, camera=RGB, radius=RADIUS)
    assert np.allclose(obs.p_base, truth, atol=1e-12)  # FK via the tree = FK via the chain
    assert np.allclose(obs.p_cam, p_c, atol=1e-9)  # exact area model
    assert obs.labels == tuple(f"f{i}" for i in range(len(q8)))
    assert obs.stamps.tolist() == [0.5 * i for i in range(len(q8))]
    assert obs.cov_cam is not None and obs.cov_cam.shape == (len(q8), 3, 3)
    printed = load_observations(path, robot=robot, camera=RGB, radius=RADIUS,
                                area_model="printed")
    assert np.abs(printed.p_cam - p_c).max() > 1e-3  # (4.4) is not exact off-axis


def test_csv_positions_round_trip(tmp_path, rng):
    obs = Observations(rng.normal(size=(5, 3)), rng.normal(size=(5, 3)) + np.array([0, 0, 2]))
    path = save_observations_csv(tmp_path / "o.csv", obs)
    back = load_observations(path)
    assert np.array_equal(back.p_base, obs.p_base) and np.array_equal(back.p_cam, obs.p_cam)
    assert back.cov_cam is None


def test_csv_covariances_round_trip_exactly(tmp_path, rng):
    """What ``--save-observations`` writes from a log: the full camera-frame covariance,
    read back to the same floats (symmetric: the upper triangle mirrored)."""
    L = np.tril(rng.normal(size=(5, 3, 3))) * 1e-3 + np.eye(3) * 1e-3
    cov = L @ L.transpose(0, 2, 1)
    obs = Observations(rng.normal(size=(5, 3)), rng.normal(size=(5, 3)) + np.array([0, 0, 2]),
                       cov_cam=cov)
    back = load_observations(save_observations_csv(tmp_path / "o.csv", obs))
    assert back.cov_cam is not None and np.array_equal(back.cov_cam, cov)
    assert "cov_xy_c" in (tmp_path / "o.csv").read_text().splitlines()[0]
    bad = tmp_path / "bad.csv"
    head = "x_b,y_b,z_b,x_c,y_c,z_c,sigma_x_c,sigma_y_c,sigma_z_c,cov_xx_c,cov_xy_c,cov_xz_c," \
        "cov_yy_c,cov_yz_c,cov_zz_c"
    bad.write_text(f"{head}\n0,0,0,0,0,1,0.1,0.1,0.1,1,0,0,1,0,1\n")
    with pytest.raises(ObservationError, match="sigma_\\*_c or cov_\\*_c, not both"):
        load_observations(bad)
    bad.write_text(f"{head.split(',sigma')[0]},cov_xx_c,cov_xy_c,cov_xz_c,cov_yy_c,cov_yz_c,"
                   "cov_zz_c\n0,0,0,0,0,1,1,2,0,1,0,1\n")  # |xy| > sqrt(xx yy)
    with pytest.raises(ObservationError, match="row 1: cov_\\*_c is not positive definite"):
        load_observations(bad)
    # positive definite, but its condition number about 1e15: the whitening is noise
    bad.write_text(f"{head.split(',sigma')[0]},cov_xx_c,cov_xy_c,cov_xz_c,cov_yy_c,cov_yz_c,"
                   "cov_zz_c\n0,0,0,0,0,1,1e-6,0,0,1e-6,0,1e-6\n"
                   "0,0,0,0,0,1,1e-6,0.999999999999999e-6,0,1e-6,0,1e-6\n")
    with pytest.raises(ObservationError, match="row 2: cov_\\*_c is near singular"):
        load_observations(bad)


def test_json_with_camera_reference_and_sigmas(tmp_path, robot, rng):
    names, q8, truth = _joint_rows(robot, rng, 4)
    rows = [{"joints": dict(zip(names, map(float, q), strict=True)), "x_c": 0.1 * i,
             "y_c": 0.0, "z_c": 2.0, "sigma_x_c": 0.001, "sigma_y_c": 0.001,
             "sigma_z_c": 0.004} for i, q in enumerate(q8)]
    path = tmp_path / "o.json"
    path.write_text(json.dumps({"observations": rows}))
    obs = load_observations(path, robot=robot)
    assert np.allclose(obs.p_base, truth)
    assert np.allclose(obs.cov_cam[0], np.diag([1e-6, 1e-6, 16e-6]))
    # reference pair of (4.4) given in the file
    ref_rows = [{"x_b": 0, "y_b": 0, "z_b": 0, "u": RGB.cx, "v": RGB.cy, "area": 400.0}]
    p2 = tmp_path / "r.json"
    p2.write_text(json.dumps({"camera": {"width": 320, "height": 240, "fx": 262.5,
                                         "fy": 262.5, "cx": 159.75, "cy": 119.75},
                              "reference": {"area_px": 100.0, "depth_m": 2.0},
                              "observations": ref_rows}))
    o2 = load_observations(p2, area_model="printed")
    assert o2.p_cam[0] == pytest.approx([0.0, 0.0, 1.0])


@pytest.mark.parametrize("text, match", [
    ("x_b,y_b,z_b,x_c,y_c\n1,2,3,4,5\n", "row 1: missing z_c"),
    ("x_b,y_b,z_b,x_c,y_c,z_c\n1,2,3,4,5,6\n1,2,3,4,5\n", "row 2: missing z_c"),
    ("x_b,y_b,z_b,x_c,y_c,z_c\n1,2,x,4,5,6\n", "row 1, column z_b: not a number"),
    ("x_b,y_b,z_b,x_c,y_c,z_c\n", "no observations"),
    ("", "empty CSV"),
    ("x_c,y_c,z_c\n1,2,3\n", "joint angles"),
    ("x_b,y_b,z_b,u,v,area\n1,2,3,100,100,0\n", "area: must be positive"),
])
def test_bad_csv_names_the_problem(tmp_path, robot, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ObservationError, match=match):
        load_observations(p, robot=robot, camera=RGB)


def test_missing_joint_and_bad_files(tmp_path, robot, rng):
    names, _, _ = _joint_rows(robot, rng, 2)
    p = tmp_path / "j.csv"
    p.write_text(",".join([*names[:-1], "x_c", "y_c", "z_c"]) + "\n"
                 + ",".join(["0.1"] * 7 + ["0", "0", "2"]) + "\n")
    with pytest.raises(ObservationError, match=f"missing joint values .*{names[-1]}"):
        load_observations(p, robot=robot)
    with pytest.raises(ObservationError, match="cannot read"):
        load_observations(tmp_path / "none.csv")
    (tmp_path / "o.txt").write_text("x")
    with pytest.raises(ObservationError, match=r"\.csv or \.json"):
        load_observations(tmp_path / "o.txt")
    (tmp_path / "o.json").write_text("{")
    with pytest.raises(ObservationError, match="not valid JSON"):
        load_observations(tmp_path / "o.json")
    (tmp_path / "u.csv").write_text("x_b,y_b,z_b,u,v,area\n1,2,3,100,100,50\n")
    with pytest.raises(ObservationError, match="intrinsics"):
        load_observations(tmp_path / "u.csv")


def test_observations_validate_shapes():
    with pytest.raises(ObservationError, match=r"\(N, 3\)"):
        Observations(np.zeros((3, 3)), np.zeros((4, 3)))
    with pytest.raises(ObservationError, match="finite"):
        Observations(np.full((3, 3), np.nan), np.zeros((3, 3)))
    o = Observations(np.zeros((3, 3)), np.ones((3, 3)))
    assert len(o.subset(np.array([True, False, True]))) == 2
