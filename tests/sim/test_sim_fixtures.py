"""The fixture logs: present, small, and regenerated with the same messages."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np

from hri_tools.logs import schemas as sch
from hri_tools.logs.reader import LogReader

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "fixtures"


def _script():
    spec = importlib.util.spec_from_file_location("make_fixtures",
                                                  ROOT / "scripts" / "make_fixtures.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # for its dataclasses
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
    """The same messages; on another CPU, the same but for the rounding of float64
    fields (images, strings, stamps and counts identical)."""
    mod = _script()
    name = "static_obstacles.mcap"
    c = mod.compare(mod.make(name, tmp_path), FIXTURES / name)
    assert c.structure and not c.other and c.depth_pixels == 0.0, c.summary()
    assert c.ok(closed_loop=False), c.summary()


def test_the_fixture_comparison_sees_a_real_difference():
    mod = _script()
    assert not mod.compare(FIXTURES / "static_obstacles.mcap",
                           FIXTURES / "operator_approach.mcap").ok(closed_loop=False)
    a = np.array([1.0, -2.5, 3.0]).tobytes()
    head = b"\x00\x01\x00\x00"
    assert mod._float_gap(head + a, head + a) == 0.0
    b = np.array([1.0, -2.5 * (1 + 1e-15), 3.0]).tobytes()
    assert 0.0 < mod._float_gap(head + a, head + b) <= mod.FLOAT_RTOL
    c = np.array([1.0, -2.5 * (1 + 1e-6), 3.0]).tobytes()
    assert mod._float_gap(head + a, head + c) > mod.FLOAT_RTOL
    assert mod._float_gap(head + a + b"ab", head + a + b"ac") is None  # not a float
