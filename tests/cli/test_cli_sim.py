"""``hri record`` and ``hri scenarios``: output, JSON and errors."""

from __future__ import annotations

import json
import subprocess
import sys

from hri_tools.logs.reader import LogReader

HRI = [sys.executable, "-m", "cli.main"]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    """The real console script (pybullet writes to the process's stdout, below Python)."""
    return subprocess.run([*HRI, *args], capture_output=True, text=True, timeout=120)


def test_scenarios_json_and_table(hri_cli):
    r = run("scenarios", "--json")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert [x["name"] for x in rows][:4] == ["calibration", "exp1", "exp2", "exp3"]
    assert {x["name"]: x["task"] for x in rows}["sim3"] == "circle"
    code, out, _ = hri_cli("scenarios")
    assert code == 0 and "sim6" in out


def test_record_json_is_clean_and_the_log_is_written(tmp_path, hri_cli):
    """The real console script once (its stdout is the process's, where pybullet
    writes too); the text summary in-process."""
    out = tmp_path / "s.mcap"
    r = run("record", "--scenario", "sim5", "-o", str(out), "--duration", "0.2", "--seed", "3",
            "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)  # pybullet's console chatter must not reach stdout
    assert data["frames"] == 7 and data["seed"] == 3 and data["resolution"] == "320x240"
    with LogReader(out) as lr:
        assert lr.hri_metadata["scenario"] == "sim5"
    code, stdout, err = hri_cli("record", "--scenario", "sim5", "-o", tmp_path / "t.mcap",
                                "--duration", "0.1", "--no-rgb")
    assert code == 0, err
    assert "wrote" in stdout and "4 camera frames" in stdout


def test_record_errors_are_one_line_exit_2(tmp_path, hri_cli):
    for args, msg in ((["--scenario", "nope"], "unknown scenario 'nope'"),
                      (["--scenario", "sim1", "--resolution", "1x1"], "320x240 or 640x480"),
                      (["--scenario", "sim1", "--duration", "-1"], "-1 must be > 0")):
        code, _, err = hri_cli("record", *args, "-o", str(tmp_path / "x.mcap"))
        assert code == 2, (args, err)
        assert msg in err and "Traceback" not in err
        assert len(err.strip().splitlines()) == 1
