"""``hri simulate`` and ``hri control`` through the CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from cli.main import hri

ROOT = Path(__file__).resolve().parents[2]


def test_simulate_json(tmp_path):
    r = CliRunner().invoke(hri, ["simulate", "--scenario", "sim1", "--duration", "0.3",
                                 "--no-figures", "-o", str(tmp_path / "o"), "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.output)
    assert data["scenario"] == "sim1" and set(data["runs"]) == {"avoidance"}
    # the default: the inner loop in closed form
    assert data["runs"]["avoidance"]["options"]["plant"] == "inner_loop"
    assert (tmp_path / "o" / "metrics.json").exists()


def test_simulate_plant_option_and_no_avoidance_keeps_the_task_switch(tmp_path):
    r = CliRunner().invoke(hri, ["simulate", "--scenario", "sim3", "--duration", "0.2",
                                 "--no-avoidance", "--plant", "pybullet", "--no-figures",
                                 "-o", str(tmp_path / "p"), "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.output)
    run = data["runs"]["no_avoidance"]
    assert run["options"]["plant"] == "pybullet"
    terms = run["terms"]
    assert not (terms["link_repulsion"] or terms["ee_repulsion"] or terms["direction_change"])
    assert terms["task_switch"]


def _hri(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cli.main", *args], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)


def test_simulate_bad_input_is_one_line_exit_2(tmp_path, hri_cli):
    r = _hri("simulate", "--scenario", "nope", "-o", str(tmp_path))  # the real console script
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    for args in (["--scenario", "sim1", "--compare", "--no-avoidance"],
                 ["--scenario", "exp1", "--duration", "0.1"],
                 ["--scenario", "sim1", "--plant", "ode"]):
        code, _, err = hri_cli("simulate", *args, "-o", str(tmp_path))
        assert code == 2, err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_fields_and_status_codes(tmp_path):
    r = CliRunner().invoke(hri, ["control", "fields", "-o", str(tmp_path), "--json"])
    assert r.exit_code == 0, r.output
    assert len(json.loads(r.output)["figures"]) == 5
    r = CliRunner().invoke(hri, ["control", "status-codes", "--json"])
    assert r.exit_code == 0
    assert {row["name"] for row in json.loads(r.output)} >= {"singular_stop", "invalid_value"}
