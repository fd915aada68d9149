"""`hri doctor --config`: a log of another robot (the Panda fixture) is checked against
that robot's URDF (joint names and limits), not the bundled stand-in's."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from hri_tools.logs import LogReader, LogWriter

ROOT = Path(__file__).resolve().parents[2]
LOG = ROOT / "fixtures" / "panda_approach.mcap"
CONFIG = ROOT / "fixtures" / "panda.yaml"


def _checks(out: str) -> dict[str, dict]:
    return {c["name"]: c for c in json.loads(out)["checks"]}


def test_without_config_the_stand_in_names_are_not_the_logs(hri_cli):
    code, out, err = hri_cli("doctor", LOG, "--json")
    assert code == 0, err
    c = _checks(out)["joint names /joint_states"]
    assert c["status"] == "warned" and "DIA10" in c["detail"] and "--config" in c["detail"]


def test_with_the_robots_config_names_and_limits_pass(hri_cli):
    code, out, err = hri_cli("doctor", LOG, "--config", CONFIG, "--json")
    assert code == 0, err
    checks = _checks(out)
    assert checks["joint names /joint_states"]["status"] == "passed"
    assert checks["joint values (URDF)"]["status"] == "passed"


def test_a_value_beyond_the_robots_limits_fails_with_exit_2(hri_cli, tmp_path):
    """The Panda's joint 4 lies in [-3.07, -0.07] rad: a reading of +3 rad is not one of
    this robot, which only the Panda's URDF can tell."""
    with LogReader(LOG) as r:
        msgs = [m for _, m in r.decoded("/joint_states")][:5]
    path = tmp_path / "bad.mcap"
    with LogWriter(path) as w:
        for m in msgs:
            q = np.asarray(m.position, dtype=float).copy()
            q[list(m.names).index("panda_joint4")] = 3.0
            w.write_joint_state(m.stamp_ns, m.names, q)
    code, out, err = hri_cli("doctor", path, "--config", CONFIG, "--json")
    assert code == 2, (out, err)
    c = _checks(out)["joint values (URDF)"]
    assert c["status"] == "failed" and "panda_joint4" in c["detail"]


def test_a_config_that_does_not_load_is_one_line(hri_cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    shutil.copy(CONFIG, bad)
    text = bad.read_text()
    assert "pybullet_data:franka_panda/panda.urdf" in text
    bad.write_text(text.replace("pybullet_data:franka_panda/panda.urdf",
                                str(tmp_path / "gone.urdf")))
    code, _, err = hri_cli("doctor", LOG, "--config", bad)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "gone.urdf" in err, err
