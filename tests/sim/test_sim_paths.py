"""Time-parametrised paths and point obstacles."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.sim._bullet import Bullet
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.obstacles import point_obstacle_from_dict, world_from_dict
from hri_tools.sim.paths import path_from_dict


def test_keyframes_hold_loop_pingpong():
    d = {"type": "keyframes", "times": [1.0, 3.0], "points": [[0, 0, 0], [2, 0, 0]]}
    hold = path_from_dict(d, "p")
    assert hold.position(0.0)[0] == 0 and hold.position(2.0)[0] == 1 and \
        hold.position(9.0)[0] == 2
    loop = path_from_dict({**d, "repeat": "loop"}, "p")
    assert loop.position(4.0)[0] == pytest.approx(1.0)  # 4 → 2 after one 2 s period
    ping = path_from_dict({**d, "repeat": "pingpong"}, "p")
    assert ping.position(4.0)[0] == pytest.approx(1.0)  # on the way back
    assert ping.position(4.5)[0] == pytest.approx(0.5)
    np.testing.assert_allclose(hold.velocity(2.0), [1.0, 0, 0], atol=1e-6)


def test_oscillate_and_static():
    osc = path_from_dict({"type": "oscillate", "center": [1, 2, 3], "amplitude": [0, 0.5, 0],
                          "period": 4.0}, "p")
    np.testing.assert_allclose(osc.position(1.0), [1, 2.5, 3])
    np.testing.assert_allclose(osc.position(3.0), [1, 1.5, 3])
    st = path_from_dict({"type": "static", "position": [1, 2, 3]}, "p")
    np.testing.assert_allclose(st.position(100.0), [1, 2, 3])


@pytest.mark.parametrize(("d", "message"), [
    ({"type": "keyframes", "times": [0, 0], "points": [[0, 0, 0], [1, 1, 1]]},
     "strictly increasing"),
    ({"type": "keyframes", "times": [0, 1], "points": [[0, 0, 0]]}, "expected 2 points"),
    ({"type": "oscillate", "center": [0, 0, 0], "amplitude": [0, 0, 0], "period": 0},
     "period: must be positive"),
    ({"type": "static", "position": [0, 0]}, "position: expected a list of 3 numbers"),
    ({"type": "static", "position": [0, 0, 0], "speed": 1}, "speed: unknown key"),
    ("fast", "expected a mapping"),
])
def test_bad_paths(d, message):
    with pytest.raises(ScenarioError, match=message):
        path_from_dict(d, "obstacles[0].path")


def test_point_obstacle_moves_its_body():
    b = Bullet()
    o = point_obstacle_from_dict({"name": "ball", "radius": 0.05, "path": {
        "type": "keyframes", "times": [0, 1], "points": [[0, 0, 1], [1, 0, 1]]}}, "o")
    (body,) = o.build(b)
    o.update(0.5)
    pos, _ = b.call("getBasePositionAndOrientation", body)
    np.testing.assert_allclose(pos, [0.5, 0, 1], atol=1e-9)
    np.testing.assert_allclose(o.pose(0.5)[:3, 3], [0.5, 0, 1])
    b.close()
    with pytest.raises(ScenarioError, match="name: expected a non-empty string"):
        point_obstacle_from_dict({"radius": 0.1, "path": {"type": "static",
                                                          "position": [0, 0, 0]}}, "o")
    assert world_from_dict(None).wall_x is None
    with pytest.raises(ScenarioError, match=r"world\.floor: expected true or false"):
        world_from_dict({"floor": "yes"})
