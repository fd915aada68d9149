"""The extrinsics file: T_bd = T_bc T_cd (4.10)-(4.11), round trips, validation."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from hri_tools.calibration import (
    Extrinsics,
    ExtrinsicsError,
    from_solution,
    load_extrinsics,
    save_extrinsics,
    so3,
    t_cd_from_offset,
)
from hri_tools.calibration.extrinsics import to_dict
from hri_tools.geometry.transforms import homogeneous


def _ext(rng) -> Extrinsics:
    A = rng.normal(size=(6, 6)) * 1e-3
    return Extrinsics(homogeneous(so3.exp([0.3, -1.2, 0.7]), [0.2, -2.0, 1.0]),
                      t_cd_from_offset([0.025, 0.0, 0.0]), A @ A.T, "robust", 1.25, 40, 38,
                      "obs.csv")


def test_t_bd_is_4_10_and_4_11(rng):
    e = _ext(rng)
    R_bc, p_bc = e.T_bc[:3, :3], e.T_bc[:3, 3]
    p_cd = np.array([0.025, 0.0, 0.0])
    assert np.allclose(e.T_bd[:3, 3], p_bc + R_bc @ p_cd)  # (4.10)
    assert np.allclose(e.T_bd[:3, :3], R_bc @ np.eye(3))  # (4.11)


@pytest.mark.parametrize("suffix", [".yaml", ".yml", ".json"])
def test_round_trip_and_stable_bytes(tmp_path, rng, suffix):
    e = _ext(rng)
    path = save_extrinsics(tmp_path / f"x{suffix}", e)
    back = load_extrinsics(path)
    assert np.allclose(back.T_bc, e.T_bc, atol=1e-12)
    assert np.allclose(back.T_bd, e.T_bd, atol=1e-12)
    assert np.allclose(back.covariance_bc, e.covariance_bc)
    assert (back.solver, back.n_observations, back.n_inliers) == ("robust", 40, 38)
    again = save_extrinsics(tmp_path / f"y{suffix}", back)
    assert again.read_bytes() == path.read_bytes()
    data = (json.loads if suffix == ".json" else yaml.safe_load)(path.read_text())
    assert data["transforms"]["T_bd"]["child"] == "camera_depth_optical_frame"
    assert len(data["uncertainty"]["T_bd"]["position_sigma_mm"]) == 3


def _mutate(tmp_path, rng, change) -> str:
    d = to_dict(_ext(rng))
    change(d)
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(d))
    return str(p)


@pytest.mark.parametrize("change, match", [
    (lambda d: d.update(format="other"), "format"),
    (lambda d: d.update(version=9), "version"),
    (lambda d: d["transforms"].pop("T_bc"), "T_bc and T_cd"),
    (lambda d: d["transforms"]["T_bc"].update(rotation_wxyz=[1, 1, 0, 0]), "unit quaternion"),
    (lambda d: d["transforms"]["T_bc"].update(translation=[1, 2]), "translation"),
    (lambda d: d["transforms"]["T_bc"]["matrix"][0].__setitem__(3, 5.0), "matrix"),
    (lambda d: d["transforms"]["T_bd"]["translation"].__setitem__(0, 9.0), "T_bd"),
    (lambda d: d["transforms"]["T_cd"].update(child="camera_link"), "child"),
])
def test_bad_files_name_the_field(tmp_path, rng, change, match):
    with pytest.raises(ExtrinsicsError, match=match):
        load_extrinsics(_mutate(tmp_path, rng, change))


def test_unreadable_and_wrong_suffix(tmp_path, rng):
    with pytest.raises(ExtrinsicsError, match="cannot read"):
        load_extrinsics(tmp_path / "missing.yaml")
    (tmp_path / "bad.yaml").write_text("a: [1, 2\n")
    with pytest.raises(ExtrinsicsError, match="not valid YAML"):
        load_extrinsics(tmp_path / "bad.yaml")
    with pytest.raises(ExtrinsicsError, match=r"\.yaml"):
        save_extrinsics(tmp_path / "x.txt", _ext(rng))
    assert not (tmp_path / "x.txt").exists()


def test_from_solution_reorthonormalises_and_refuses_non_rotations():
    R = so3.exp([0.1, 0.2, 0.3]) + 1e-9
    e = from_solution(R, np.zeros(3), np.eye(4))
    assert np.allclose(e.T_bc[:3, :3].T @ e.T_bc[:3, :3], np.eye(3), atol=1e-14)
    with pytest.raises(ExtrinsicsError):
        from_solution(np.diag([1.0, 1.0, 2.0]), np.zeros(3), np.eye(4))
