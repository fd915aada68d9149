"""The fixture logs: present, small, and regenerated with the same messages."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

from hri_tools.logs import schemas as sch
from hri_tools.logs.reader import LogReader

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "fixtures"


def _script():
    spec = importlib.util.spec_from_file_location("make_fixtures",
                                                  ROOT / "scripts" / "make_fixtures.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_fixtures_exist_and_are_small():
    mod = _script()
    for name, (scenario, _, seed) in mod.FIXTURES.items():
        path = FIXTURES / name
        assert path.stat().st_size < 6e6, name
        with LogReader(path) as r:
            meta = r.hri_metadata
            assert meta["scenario"] == scenario and meta["seed"] == str(seed)
            assert meta["resolution"] == "320x240"
            for topic in (sch.DEPTH_TOPIC, sch.RGB_TOPIC, sch.GT_LABELS_TOPIC,
                          sch.JOINT_STATES_TOPIC, sch.GT_CAMERA_POSE_TOPIC):
                assert r.topics[topic].count > 0, (name, topic)


def test_operator_fixture_shows_the_operator_near_the_moving_arm():
    with LogReader(FIXTURES / "operator_approach.mcap") as r:
        assert json.loads(r.hri_metadata["obstacles"]) == ["operator"]
        seen = [int((f.array == 1000).sum()) for f in r.labels()]
        assert seen[0] == 0 and max(seen) > 5000  # walks into view
        js = r.joint_states()
        assert abs(js.position[-1] - js.position[0]).max() > 0.05  # the arm moves


def test_regenerating_a_fixture_gives_the_same_messages(tmp_path):
    mod = _script()
    name = "static_obstacles.mcap"
    new = mod.make(name, tmp_path)
    assert mod.messages(new) == mod.messages(FIXTURES / name)
