"""Table 3.1 simulations on the simulated plant (short runs): the loop, the plants,
metrics, figures."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hri_tools.control import Circle, Waypoints
from hri_tools.replay.sim_metrics import compare, run_metrics
from hri_tools.replay.sim_report import simulate, summary
from hri_tools.replay.simulate import (
    SimulateError,
    obstacle_centres,
    plant_for,
    reference_for,
    run_scenario,
    terms_for,
)
from hri_tools.sim.scenarios import load_scenario
from hri_tools.sim.scene import Scene


def test_references_and_terms_follow_table_3_1():
    s1, s3, s5 = (load_scenario(n) for n in ("sim1", "sim3", "sim5"))
    assert isinstance(reference_for(s1), Waypoints)
    circle = reference_for(s3)
    assert isinstance(circle, Circle)
    assert np.allclose(circle.point(0.0)[0], s3.p0)  # starts at p_0
    t1 = terms_for(s1, True)
    assert t1.link_repulsion and t1.ee_repulsion and t1.direction_change
    t3 = terms_for(s3, True)
    assert t3.link_repulsion and not t3.ee_repulsion and t3.task_switch
    off = terms_for(s5, False)
    assert not (off.link_repulsion or off.ee_repulsion or off.direction_change)
    assert off.task_switch  # the §3.4 switch belongs to the task, in both runs


@pytest.fixture(scope="module")
def sim1_runs():
    # 15 s: each corner of the rectangle is held 4.5 s (sim1.yaml's task.hold), and the
    # obstacle comes nearest while the rectangle runs
    return [run_scenario("sim1", avoidance=av, duration=15.0) for av in (True, False)]


def test_sim1_reaches_the_waypoints_and_avoidance_keeps_links_farther(sim1_runs):
    a, b = sim1_runs
    ma, mb = run_metrics(a), run_metrics(b)
    for m in (ma, mb):
        assert m["waypoints"]["reached"] == 4 and m["task_completed"] and m["stopped"] is None
        assert np.all(np.diff(m["waypoints"]["times_s"]) > 0)
        assert m["cycles"] == 7500
    c = compare(ma, mb)
    assert c["difference"]["min_link_eta_m"] > 0  # larger with avoidance
    assert c["difference"]["min_link_eta_m"] == pytest.approx(
        ma["min_link_eta_m"] - mb["min_link_eta_m"], abs=1e-12)
    assert ma["true_min_chain_obstacle_distance_m"] > mb["true_min_chain_obstacle_distance_m"]
    # the controller saw the obstacles where pybullet has them
    assert a.obstacle_points.shape == (7500, 3, 3)


def test_metrics_are_json_and_counts_add_up(sim1_runs):
    m = run_metrics(sim1_runs[0])
    text = json.dumps(m, allow_nan=False)
    assert "series" in json.loads(text)
    assert m["status_counts"]["link_obstacle"] == m["cycles"]
    assert len(m["series"]["t_s"]) == len(m["series"]["position_error_m"]) == 750  # 10th cycle


def test_circle_switches_to_regulation_and_recovers():
    run = run_scenario("sim5", avoidance=True, duration=5.6)
    m = run_metrics(run)
    sw = m["switches"]
    assert sw and sw[0]["regulating"] and sw[0]["distance_m"] < 0.6
    R = run.records
    reg = R["regulating"]
    assert reg.any()
    k = np.nonzero(reg)[0]
    assert np.all(R["tau"][k] == R["tau"][k[0]])  # the reference clock pauses
    assert m["status_counts"]["regulating"] == int(reg.sum())


def test_simulate_writes_metrics_and_figures(tmp_path):
    out = simulate("sim3", tmp_path / "s3", mode="compare", duration=0.4)
    names = sorted(p.name for p in (tmp_path / "s3").iterdir())
    assert "metrics.json" in names
    for fig in ("ee_position.png", "errors.png", "cartesian_control.png", "joint_control.png",
                "min_distance.png", "trajectory.png"):
        assert fig in names
    saved = json.loads((tmp_path / "s3" / "metrics.json").read_text())
    assert set(saved["runs"]) == {"avoidance", "no_avoidance"}
    assert "comparison" in saved
    assert "series" not in summary(out)["runs"]["avoidance"]
    # same inputs, same bytes
    simulate("sim3", tmp_path / "again", mode="compare", duration=0.4, figures=False)
    first = json.loads((tmp_path / "s3" / "metrics.json").read_text())
    again = json.loads((tmp_path / "again" / "metrics.json").read_text())
    first.pop("figures")
    again.pop("figures")
    assert first == again


def test_obstacle_centres_are_the_scene_poses():
    for name in ("sim1", "sim3"):  # oscillating and keyframe paths, static spheres
        sc = load_scenario(name)
        scene = Scene(sc.build_obstacles(), world=sc.world, mode="kinematic", noise=False,
                      rgb=False)
        C = obstacle_centres(scene.obstacles, 6000, scene.plant.dt)
        for k in range(0, 6000, 37):
            scene.plant.steps = k  # the scene's clock at t = k dt
            want = np.array([T[:3, 3] for T in scene.obstacle_poses()])
            np.testing.assert_array_equal(C[k], want)
        scene.close()


def test_default_plant_is_the_closed_form_inner_loop_and_equals_pybullet():
    sc = load_scenario("sim5")
    assert plant_for(sc, None) == "inner_loop"
    with pytest.raises(SimulateError, match="plant 'ode' is not one of"):
        plant_for(sc, "ode")
    a = run_scenario(sc, duration=1.0)
    b = run_scenario(sc, duration=1.0, plant="pybullet")
    assert (a.plant, b.plant) == ("inner_loop", "pybullet")
    for name in ("theta", "u", "e_p", "eta"):
        np.testing.assert_allclose(a.records[name], b.records[name], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(a.records["status"], b.records["status"])
    np.testing.assert_allclose(a.truth_min, b.truth_min, atol=1e-9)
    assert run_metrics(a)["options"]["plant"] == "inner_loop"
    k = run_scenario(sc, duration=0.2, plant="kinematic")
    R = k.records
    # the kinematic plant integrates (3.1): the next θ is θ + u dt exactly
    np.testing.assert_allclose(R["theta"][1:], R["theta"][:-1] + R["u"][:-1] * k.dt,
                               rtol=0, atol=1e-12)
