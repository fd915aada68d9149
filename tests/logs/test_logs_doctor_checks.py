"""``doctor_checks``' joint-name check: the hint to give ``--config`` shows exactly
when no robot was given (the bundled stand-in compared), never when one was, even
the stand-in itself (tests/logs/test_logs_doctor_robot.py has the case without)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PANDA_LOG = ROOT / "fixtures" / "panda_approach.mcap"
PANDA_CONFIG = ROOT / "fixtures" / "panda.yaml"
STAND_IN_LOG = ROOT / "fixtures" / "static_obstacles.mcap"


def _names_check(hri_cli, *args: object) -> dict:
    code, out, err = hri_cli("doctor", *args, "--json")
    assert code == 0, err
    return next(c for c in json.loads(out)["checks"] if c["name"] == "joint names /joint_states")


@pytest.mark.parametrize("config", ["stand-in", "panda"])
def test_a_given_robot_whose_names_differ_gets_no_config_hint(hri_cli, tmp_path, config):
    """The stand-in given by a configuration without ``robot.urdf`` on the Panda's log,
    the Panda's profile on a stand-in log: warned, the robot named, no hint."""
    if config == "stand-in":
        path = tmp_path / "stand_in.yaml"
        path.write_text("{}\n")
        log, robot = PANDA_LOG, "of the robot in URDF order"
    else:
        path, log, robot = PANDA_CONFIG, STAND_IN_LOG, "of the robot of panda.urdf in URDF order"
    c = _names_check(hri_cli, log, "--config", path)
    assert c["status"] == "warned" and robot in c["detail"], c
    assert "--config" not in c["detail"] and "DIA10" not in c["detail"], c
