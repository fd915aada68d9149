"""Scenario files: every bundled one parses; stored configurations do what they claim."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from hri_tools.geometry.transforms import invert, transform_points
from hri_tools.robot import limit_margin
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.kinect import camera_model, look_at_pose
from hri_tools.sim.plant import Plant
from hri_tools.sim.scenarios import list_scenarios, load_scenario, parse_scenario, scenario_names

P0 = np.array([0.816, 0.656, 1.337])


def test_all_bundled_scenarios_parse():
    names = scenario_names()
    assert names == ["calibration", "exp1", "exp2", "exp3", "sim1", "sim2", "sim3", "sim4",
                     "sim5", "sim6", "singular"]
    by = {s.name: s for s in list_scenarios()}
    # Table 3.1: tasks, controls and avoidance
    table = {"sim1": ("waypoints", "position", ["links", "ee"]),
             "sim2": ("waypoints", "pose", ["links", "ee"]),
             "sim3": ("circle", "position", ["links"]), "sim4": ("circle", "pose", ["links"]),
             "sim5": ("circle", "position", ["links", "ee"]),
             "sim6": ("circle", "pose", ["links", "ee"])}
    for name, (task, control, avoid) in table.items():
        t = by[name].task
        assert (t["type"], t["control"], t["avoidance"]) == (task, control, avoid)
    # I and II share static obstacles; III-VI share others
    def statics(n):
        return [o["path"]["position"] for o in by[n].obstacles if o["path"]["type"] == "static"]
    assert statics("sim1") == statics("sim2") and statics("sim3") == statics("sim6")
    assert statics("sim1") != statics("sim3")
    assert all(o["kind"] == "operator" for n in ("exp1", "exp2", "exp3")
               for o in by[n].obstacles)
    assert by["exp1"].task["type"] == "regulation" and by["exp3"].task["type"] == "circle"


def test_start_configuration_reaches_p0_well_inside_limits(robot):
    chain = robot.chain("arm_left")
    for sc in list_scenarios():
        q = sc.q0_vector(robot)
        np.testing.assert_allclose(sc.p0, P0)
        T = chain.link_pose(q[robot.chain_indices("arm_left")])
        np.testing.assert_allclose(T[:3, 3], P0, atol=1e-6)
        np.testing.assert_allclose(-T[:3, 2], [1, 0, 0], atol=1e-6)  # tool points forward
        assert limit_margin(q, robot.lower, robot.upper).min() > 0.75


def test_circle_passes_through_p0_and_static_obstacles_of_iii_vi_stay_beyond_rho():
    for name in ("sim3", "sim4", "sim5", "sim6"):
        sc = load_scenario(name)
        ref = sc.reference()
        pts = np.array([ref.at(t)[0] for t in np.linspace(0, 10, 101)])
        np.testing.assert_allclose(pts[0], P0, atol=1e-12)
        assert np.allclose(np.linalg.norm(pts - sc.task["circle"]["center"], axis=1), 0.1)
        for o in sc.build_obstacles():
            if o.path.kind == "static":
                assert np.linalg.norm(pts - o.path.position(0), axis=1).min() > 0.6 + 0.04


def test_scenarios_are_designed_to_test_their_claim(robot):
    """What the issue asks of the scenarios, on their geometry: I and II hold each
    corner (the task runs ~14 s, not 1 s); the pass of III-VI goes within ρ/3 of
    the circle's −y side, where the EE is parked during it; in Exp. 2 the operator's
    hand is raised above the last waypoint, on the far side from the third; the
    singular scenario's waypoint is out of the arm's reach."""
    for name in ("sim1", "sim2"):
        assert load_scenario(name).task["hold"] >= 4.0
    for name in ("sim3", "sim4", "sim5", "sim6"):
        sc = load_scenario(name)
        (moving,) = [o for o in sc.build_obstacles() if o.path.kind != "static"]
        side = np.array(sc.task["circle"]["center"]) - [0.0, 0.1, 0.0]  # the −y point
        path = np.array([moving.path.position(t) for t in np.linspace(0, 18, 1801)])
        assert np.linalg.norm(path - side, axis=1).min() < 0.2
    sc = load_scenario("exp2")
    wps = np.array(sc.task["waypoints"])
    hand = np.array(sc.obstacles[0]["reach_target"])
    up = (wps[3] - wps[2]) / np.linalg.norm(wps[3] - wps[2])
    assert sc.task["hold"] > 0 and np.dot(hand - wps[3], up) > 0.1  # beyond the last corner
    assert np.linalg.norm(hand - wps[3]) < 0.2
    sc = load_scenario("singular")
    chain = robot.chain("arm_left")
    rng = np.random.default_rng(0)
    qs = rng.uniform(chain.lower, chain.upper, (4000, chain.n))
    ee = np.array([chain.link_pose(q)[:3, 3] for q in qs])  # brute-force workspace
    assert np.linalg.norm(ee - sc.task["waypoints"][0], axis=1).min() > 0.1


def test_calibration_poses_show_the_target_where_stored(robot):
    sc = load_scenario("calibration")
    chain = robot.chain("arm_left")
    targets = np.array(sc.motion["targets"])
    cam_pos = np.array(sc.camera["position"])
    T_bd = look_at_pose(cam_pos, sc.camera["look_at"])
    rgb = camera_model(sc.sensor_config().rgb, (320, 240))
    for qc, p in zip(sc.motion["poses"], targets, strict=True):
        T = chain.link_pose(np.array(qc), "arm_left_target")
        np.testing.assert_allclose(T[:3, 3], p, atol=1e-6)
        assert limit_margin(qc, chain.lower, chain.upper).min() >= 0.3
        aim = (cam_pos - p) / np.linalg.norm(cam_pos - p)
        assert np.degrees(np.arccos(-T[:3, 2] @ aim)) < 21  # tool within 20° of the camera
        uv = rgb.project(transform_points(invert(T_bd), p[None]))[0]
        assert 20 < uv[0] < 300 and 20 < uv[1] < 220
    # the targets span 3-D: not collinear, not coplanar
    s = np.linalg.svd(targets - targets.mean(0), compute_uv=False)
    assert s[2] > 0.1 * s[0]


def test_calibration_motion_pauses_on_each_pose(robot):
    sc = load_scenario("calibration")
    motion = sc.build_motion(robot)
    plant = Plant("inner_loop")
    plant.reset(sc.q0_vector(robot))
    chain, idx = robot.chain("arm_left"), robot.chain_indices("arm_left")
    # the middle of each pause
    mids = [(a + b) / 2 for a, b in zip(motion.times[2::2], motion.times[3::2], strict=True)]
    errs = []
    steps = round(motion.times[-1] / plant.dt)
    targets = iter(sc.motion["targets"])
    nxt = mids.pop(0)
    for _ in range(steps):
        plant.step(motion.command(plant.t, plant.q()))
        if plant.t >= nxt:
            p = chain.link_pose(plant.q()[idx], "arm_left_target")[:3, 3]
            errs.append(np.linalg.norm(p - next(targets)))
            if not mids:
                break
            nxt = mids.pop(0)
    assert len(errs) == 10 and max(errs) < 1e-3
    assert motion.times[-1] <= sc.duration
    plant.close()


def _base() -> dict:
    with open(_path("sim1")) as f:
        return yaml.safe_load(f)


def _path(name: str) -> str:
    from importlib import resources

    return str(resources.files("hri_tools.sim") / "scenarios" / f"{name}.yaml")


@pytest.mark.parametrize(("edit", "message"), [
    (lambda d: d.pop("task"), r"task: missing"),
    (lambda d: d.update(colour="red"), r"colour: unknown key"),
    (lambda d: d["task"].update(type="spiral"), r"task.type: 'spiral' is not one of"),
    (lambda d: d["task"]["waypoints"].__setitem__(0, [1, 2]),
     r"task.waypoints\[0\]: expected a list of 3 numbers"),
    (lambda d: d["obstacles"][0].update(radius=-1), r"obstacles\[0\].radius: must be positive"),
    (lambda d: d["obstacles"][0]["path"].update(type="teleport"), r"path.type: 'teleport'"),
    (lambda d: d.update(duration="long"), r"duration: expected a number"),
    (lambda d: d["q0"].pop("torso_joint_b1"), r"q0: missing joint values: torso_joint_b1"),
    (lambda d: d["q0"].update(elbow=0.1), r"my.yaml: q0.elbow: not a joint of dia10_stand_in"),
])
def test_bad_scenarios_name_the_field(robot, edit, message):
    d = _base()
    edit(d)
    with pytest.raises(ScenarioError, match=message):
        sc = parse_scenario(d, "my.yaml")
        sc.q0_vector(robot)


def test_scenario_files_and_names(tmp_path):
    with pytest.raises(ScenarioError, match="unknown scenario 'sim9'"):
        load_scenario("sim9")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(ScenarioError, match=r"bad.yaml: not valid YAML \(line"):
        load_scenario(str(bad))
    good = tmp_path / "mine.yaml"
    with open(_path("sim1")) as f:
        good.write_text(f.read().replace("name: sim1", "name: mine"))
    assert load_scenario(str(good)).name == "mine"
