"""The ``task`` section (the replayed task of a log that records none) and the
``pybullet_data:`` URDF prefix."""

from __future__ import annotations

from pathlib import Path

import pybullet_data
import pytest

from hri_tools import config

PANDA = {"urdf": "pybullet_data:franka_panda/panda.urdf",
         "chains": {"arm": {"base": "panda_link0", "tip": "panda_hand"}}}


def test_pybullet_data_prefix_is_the_installed_file():
    c = config.from_dict({"robot": PANDA})
    want = Path(pybullet_data.getDataPath()).resolve() / "franka_panda" / "panda.urdf"
    assert c.robot.urdf == str(want) and want.is_file()
    assert config.from_dict({"robot": {**PANDA, "urdf": "/abs/x.urdf"}}).robot.urdf == \
        "/abs/x.urdf"


def test_a_task_section_is_read():
    c = config.from_dict({"task": {"type": "circle", "control": "position",
                                   "circle": {"center": [0.3, 0.0, 0.5], "radius": 0.05,
                                              "normal": [0, 0, 1], "period": 4}}})
    assert c.task.type == "circle" and c.task.circle.center == [0.3, 0.0, 0.5]
    assert c.task.circle.normal == [0.0, 0.0, 1.0] and c.task.avoidance == ["links", "ee"]
    assert config.Config().task.type == ""  # unset: the regulation at the start pose


@pytest.mark.parametrize("task, key, text", [
    ({"type": "spiral"}, "task.type", "is not one of \"\" (unset), regulation"),
    ({"control": "joint"}, "task.control", "is not one of"),
    ({"type": "waypoints"}, "task.waypoints", "needs at least one point"),
    ({"type": "waypoints", "waypoints": [[0, 0, 0], [1, 2]]}, "task.waypoints[1]",
     "expected 3 values, got 2"),
    ({"type": "waypoints", "waypoints": [[0, 0, 11]]}, "task.waypoints[0]", "|x| ≤ 10 m"),
    ({"type": "waypoints", "waypoints": [[0, 0, float("nan")]]}, "task.waypoints[0][2]",
     "finite"),
    ({"waypoints": [[0, 0, 0]]}, "task.waypoints", "not waypoints"),
    ({"type": "circle"}, "task.circle.center", "needs a center"),
    ({"type": "circle", "circle": {"center": [0, 0, 1], "normal": [0, 0, 0]}},
     "task.circle.normal", "must not be zero"),
    ({"type": "regulation", "circle": {"center": [0, 0, 1]}}, "task.circle", "not circle"),
    ({"avoidance": ["links", "links"]}, "task.avoidance[1]", "each once"),
    ({"tolerance": 0}, "task.tolerance", "out of range"),
    ({"hold": -1}, "task.hold", "out of range"),
    ({"circle": {"radius": 0}}, "task.circle.radius", "out of range"),
])
def test_a_bad_task_names_the_key(task, key, text):
    with pytest.raises(config.ConfigError) as err:
        config.from_dict({"task": task})
    assert err.value.key == key and text in str(err.value)


def test_config_check_refuses_a_bad_task(hri_cli, tmp_path):
    p = tmp_path / "t.yaml"
    p.write_text("task: {type: waypoints, waypoints: [[0.3, 0.0]]}\n")
    code, _, err = hri_cli("config", "check", p)
    assert code == 2
    assert err.strip().splitlines() == [
        f"hri: error: {p}: task.waypoints[0]: expected 3 values, got 2"]
