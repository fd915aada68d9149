"""``hri calibrate``: protocol, observations → extrinsics file, plot, and bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from cli import common
from cli.main import hri
from hri_tools.calibration import Observations, load_extrinsics
from hri_tools.calibration.observations import save_observations_csv
from hri_tools.geometry.transforms import euler_zyx_to_matrix

R_TRUE = euler_zyx_to_matrix([0.0, 0.0, -np.pi / 2])
P_TRUE = np.array([0.2, -2.0, 1.0])


def call(monkeypatch, capsys, *args: str) -> tuple[int, str, str]:
    """Run the CLI in-process through the same error mapping as the console script."""
    monkeypatch.setattr(sys, "argv", ["hri", *args])
    code = common.run(hri)
    out = capsys.readouterr()
    return code, out.out, out.err


def _obs_csv(tmp_path, n=12, seed=0, outliers=0, collinear=False):
    rng = np.random.default_rng(seed)
    if collinear:
        p_b = P_TRUE + np.linspace(0, 1, n)[:, None] * [0.3, 2.0, 0.1]
    else:
        p_b = rng.uniform([-0.3, -0.4, 0.6], [0.7, 0.4, 1.4], size=(n, 3))
    p_c = (p_b - P_TRUE) @ R_TRUE + rng.normal(0, 0.002, (n, 3))
    p_c[:outliers] += 0.3
    return save_observations_csv(tmp_path / "obs.csv", Observations(p_b, p_c))


def test_protocol_json(monkeypatch, capsys):
    code, out, _ = call(monkeypatch, capsys, "calibrate", "--protocol", "thesis-4.1.1",
                        "--trials", "4", "--seed", "2", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["trials"] == 4 and d["points"] == 10 and d["iterations"] == 50
    assert [s["solver"] for s in d["solvers"]] == ["newton", "newton-random-start",
                                                    "closed-form", "robust"]
    assert d["truth"]["p_bc"] == [0.2, -2.0, 1.0]


def test_protocol_table_and_plot(monkeypatch, capsys, tmp_path):
    png = tmp_path / "p.png"
    code, out, _ = call(monkeypatch, capsys, "calibrate", "--protocol", "thesis-4.1.1",
                        "--trials", "3", "--plot", str(png))
    assert code == 0 and "dissertation" in out and "0.032" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("solver", ["robust", "closed-form", "newton"])
def test_observations_to_extrinsics(monkeypatch, capsys, tmp_path, solver):
    csv = _obs_csv(tmp_path, outliers=2)
    out_yaml = tmp_path / "ext.yaml"
    png = tmp_path / "res.png"
    code, out, err = call(monkeypatch, capsys, "calibrate", "--observations", str(csv),
                          "--solver", solver, "-o", str(out_yaml), "--plot", str(png), "--json")
    assert code == 0, err
    d = json.loads(out)
    ext = load_extrinsics(out_yaml)
    assert np.allclose(ext.T_bd[:3, 3], ext.T_bc[:3, 3] + ext.T_bc[:3, :3] @ [0.025, 0, 0])
    assert np.allclose(d["T_bc"]["translation"], ext.T_bc[:3, 3])
    assert len(d["residuals_mm"]) == 12
    err_p = np.linalg.norm(ext.T_bc[:3, 3] - P_TRUE)
    if solver == "robust":
        assert d["rejected"] == ["1", "2"] and err_p < 0.01
        assert len(d["T_bc"]["sigma_position_mm"]) == 3
    else:
        assert d["rejected"] == [] and err_p > 0.02
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_table_output(monkeypatch, capsys, tmp_path):
    code, out, _ = call(monkeypatch, capsys, "calibrate", "--observations",
                        str(_obs_csv(tmp_path)))
    assert code == 0 and "T_bc (RGB)" in out and "T_bd (depth)" in out and "RMS" in out


@pytest.mark.parametrize("kind, match", [
    ("few", "at least 3"),
    ("collinear", "condition number"),
    ("missing", "cannot read"),
    ("badcol", "not a number"),
])
def test_bad_input_is_one_line_and_exit_2(monkeypatch, capsys, tmp_path, kind, match):
    if kind == "few":
        path = _obs_csv(tmp_path, n=2)
    elif kind == "collinear":
        path = _obs_csv(tmp_path, collinear=True)
    elif kind == "missing":
        path = tmp_path / "nope.csv"
    else:
        path = tmp_path / "bad.csv"
        path.write_text("x_b,y_b,z_b,x_c,y_c,z_c\n1,2,3,4,five,6\n")
    code, _, err = call(monkeypatch, capsys, "calibrate", "--observations", str(path))
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and match in lines[0] and "Traceback" not in err


def test_bad_options_exit_2(monkeypatch, capsys, tmp_path):
    csv = str(_obs_csv(tmp_path))
    for args in (["calibrate"],
                 ["calibrate", "--observations", csv, "--protocol", "thesis-4.1.1"],
                 ["calibrate", "--observations", csv, "--solver", "newton",
                  "--newton-start", "1,2,3"],
                 ["calibrate", "--observations", csv, "--reference-area", "10"],
                 ["calibrate", "--observations", csv, "-o", str(tmp_path / "x.txt")]):
        code, _, err = call(monkeypatch, capsys, *args)
        assert code == 2, args
        assert "Traceback" not in err


def test_console_script_maps_errors(tmp_path):
    r = subprocess.run([sys.executable, "-m", "cli.main", "calibrate", "--observations",
                        str(tmp_path / "missing.json")], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "missing.json" in r.stderr and "Traceback" not in r.stderr
