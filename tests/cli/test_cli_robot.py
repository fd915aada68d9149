"""``hri --version``, ``hri robot``, ``hri config``: output and error handling."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from hri_tools import __version__
from hri_tools.robot import load_robot

HRI = [sys.executable, "-m", "cli.main"]


def subprocess_run(*args: str) -> subprocess.CompletedProcess[str]:
    """The real console script (one test per command; the others run in-process)."""
    return subprocess.run([*HRI, *args], capture_output=True, text=True, timeout=120)


@pytest.fixture()
def run(hri_cli):
    """``hri ARGS`` in-process, as a CompletedProcess."""

    def call(*args: str) -> subprocess.CompletedProcess[str]:
        code, out, err = hri_cli(*args)
        return subprocess.CompletedProcess(list(args), code, out, err)

    return call


def test_version(run):
    # in-process: tests/cli/test_cli_main.py runs --version through the console script
    r = run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"hri {__version__}"


def test_robot_show_json_lists_chains_joints_and_radii():
    r = subprocess_run("robot", "show", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert set(data["chains"]) == {"arm_left", "arm_right"}
    assert len(data["joints"]) == 15
    assert data["segments"]["arm_left_link_1_s"]["radius"] == 0.09
    assert data["segments"]["torso"]["radius"] == 0.15


def test_robot_show_table(run):
    r = run("robot", "show")
    assert r.returncode == 0
    assert "arm_right_joint_7_t" in r.stdout and "6.970" in r.stdout


def test_robot_fk_json_matches_library(run):
    q = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.7, -0.8]
    r = run("robot", "fk", "--chain", "arm_left", "--q", ",".join(map(str, q)), "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    chain = load_robot().chain("arm_left")
    np.testing.assert_allclose(data["pose"], chain.link_pose(q), atol=1e-12)
    np.testing.assert_allclose(data["jacobian"], chain.jacobian(q), atol=1e-12)


def test_robot_fk_point_on_link(run):
    q = [0.0] * 8
    r = run("robot", "fk", "--q", ",".join(map(str, q)), "--link", "arm_left_link_4_u",
            "--point", "0,0,0.1", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    chain = load_robot().chain("arm_left")
    T = chain.link_pose(q, "arm_left_link_4_u")
    np.testing.assert_allclose(data["point"], T[:3, :3] @ [0, 0, 0.1] + T[:3, 3], atol=1e-12)
    assert np.all(np.array(data["jacobian"])[:, 5:] == 0)


@pytest.mark.parametrize(("args", "message"), [
    (["--q", "0,0,0"], "expected 8 joint values, got 3"),
    (["--q", "0,zero,0,0,0,0,0,0"], "--q: not a comma-separated list of numbers"),
    (["--chain", "arm_middle", "--q", "0"], "unknown chain 'arm_middle'"),
    (["--q", "0,0,0,0,0,0,0,0", "--link", "wrist"], "unknown link 'wrist'"),
    (["--q", "0,0,0,0,0,0,0,0", "--point", "1,2"], "expected three numbers"),
])
def test_robot_fk_bad_input_one_line_exit_2(args, message, run):
    r = run("robot", "fk", *args)
    assert r.returncode == 2
    assert message in r.stderr
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_config_show_and_bad_config(tmp_path, run):
    r = subprocess_run("config", "show", "--json")
    assert r.returncode == 0
    data = json.loads(r.stdout)
    assert data["config"]["controller"]["k_p"] == 50.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller:\n  k_p: -1\n")
    r = run("config", "show", str(bad))
    assert r.returncode == 2
    assert r.stderr.strip() == f"hri: error: {bad}: controller.k_p: value -1.0 out of range"
    good = tmp_path / "good.yaml"
    good.write_text("filter:\n  lam: 7\nrobot:\n  segments:\n    torso: {radius: 0.2}\n")
    r = run("config", "show", str(good), "--json")
    data = json.loads(r.stdout)
    assert data["config"]["filter"]["lam"] == 7
    torso = data["config"]["robot"]["segments"]["torso"]
    assert {k: torso[k] for k in ("link", "end", "radius")} == {
        "link": "torso_link_b1", "end": "torso_link_top", "radius": 0.2}
    r = run("robot", "show", "--config", str(good), "--json")
    assert json.loads(r.stdout)["segments"]["torso"]["radius"] == 0.2
