"""The controller on another robot: `hri replay` of the Franka Panda fixture
(fixtures/panda_approach.mcap, a sphere approaching the held arm's hand) with the
Panda's profile (fixtures/panda.yaml), checked against pybullet on the Panda's own
collision geometry, computed here."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data
import pytest
import yaml
from mcap.reader import make_reader

from hri_tools import config
from hri_tools.replay.run import ReplayOptions, replay_log

ROOT = Path(__file__).resolve().parents[2]
LOG = ROOT / "fixtures" / "panda_approach.mcap"
PANDA = ROOT / "fixtures" / "panda.yaml"
EVERY = 25  # cycles between distance samples (20 Hz at 500 Hz)


def _spheres() -> list[dict]:
    with LOG.open("rb") as f:
        for rec in make_reader(f).iter_metadata():
            if rec.name == "hri":
                return json.loads(rec.metadata["spheres"])
    raise AssertionError("no hri metadata")


BULLET_MESH_MARGIN_M = 0.001  # Bullet's default collision margin of a mesh hull (m)


class PandaWorld:
    """The Panda of pybullet_data and one sphere, in a DIRECT client of its own."""

    def __init__(self, radius: float) -> None:
        self.cid = pb.connect(pb.DIRECT)
        self.body = pb.loadURDF(str(Path(pybullet_data.getDataPath()) / "franka_panda" /
                                    "panda.urdf"), useFixedBase=True, physicsClientId=self.cid)
        shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=self.cid)
        self.ball = pb.createMultiBody(0.0, shape, physicsClientId=self.cid)
        self.joints: dict[str, int] = {}
        for i in range(pb.getNumJoints(self.body, physicsClientId=self.cid)):
            info = pb.getJointInfo(self.body, i, physicsClientId=self.cid)
            self.joints[info[1].decode()] = i
            if info[12].decode() == "panda_grasptarget":
                self.tip = i

    def place(self, names: tuple[str, ...], q: np.ndarray) -> None:
        for n, v in zip(names, q, strict=True):
            pb.resetJointState(self.body, self.joints[n], float(v), physicsClientId=self.cid)

    def distance(self, names: tuple[str, ...], q: np.ndarray, centre: np.ndarray) -> float:
        """Smallest distance (m) between the Panda's collision shapes and the sphere."""
        self.place(names, q)
        pb.resetBasePositionAndOrientation(self.ball, centre.tolist(), [0, 0, 0, 1],
                                           physicsClientId=self.cid)
        pts = pb.getClosestPoints(self.body, self.ball, 2.0, physicsClientId=self.cid)
        return min(c[8] for c in pts)

    def tip_position(self, names: tuple[str, ...], q: np.ndarray) -> np.ndarray:
        self.place(names, q)
        state = pb.getLinkState(self.body, self.tip, computeForwardKinematics=True,
                                physicsClientId=self.cid)
        return np.array(state[4])

    def close(self) -> None:
        pb.disconnect(self.cid)


@pytest.fixture(scope="module")
def world():
    (sphere,) = _spheres()
    w = PandaWorld(sphere["radius"])
    yield w
    w.close()


@pytest.fixture(scope="module")
def runs():
    cfg = config.load(PANDA)
    return {av: replay_log(LOG, cfg, ReplayOptions(avoidance=av)) for av in (True, False)}


def true_minimum(run, world: PandaWorld) -> float:
    """min over the run (every EVERY cycles) of the true robot-sphere distance, from the
    replayed configurations and the sphere's straight line of the log's metadata."""
    (s,) = _spheres()
    start, velocity = np.array(s["start"]), np.array(s["velocity"])
    d = [world.distance(run.joint_names, run.q[k], start + velocity * (run.t0 + k * run.dt))
         for k in range(0, len(run.q), EVERY)]
    return float(min(d))


def test_avoidance_keeps_the_panda_farther_from_the_sphere(runs, world):
    with_av, without = true_minimum(runs[True], world), true_minimum(runs[False], world)
    # measured: 0.050 m with avoidance, 0.030 m without (docs/own-robot.md)
    assert with_av > without + 0.01
    moved = np.abs(runs[True].q - runs[True].q[0]).max()
    assert moved > 0.1  # rad: the arm gave way
    assert np.abs(runs[False].q - runs[False].q[0]).max() < 1e-9  # regulation at rest
    # the replay's own ground truth: the exact distance to the convex hulls of the Panda's
    # meshes, which Bullet inflates by its 1 mm collision margin (docs/simulation.md)
    for av, d in ((True, with_av), (False, without)):
        assert runs[av].truth_min_robot.size
        assert abs(float(runs[av].truth_min_robot.min()) - (d + BULLET_MESH_MARGIN_M)) < 1e-4
    assert runs[True].task == {"type": "regulation", "control": "position",
                               "avoidance": ["links", "ee"]}  # the profile's task section


def test_compiled_cycles_match_python_on_seven_joints():
    cfg = config.load(PANDA)
    opt = ReplayOptions(end=0.8)
    fast, slow = replay_log(LOG, cfg, opt), replay_log(LOG, cfg, opt, compiled=False)
    assert fast.q.shape[1] == 9 and len(fast.q) == 400
    np.testing.assert_array_equal(fast.q, slow.q)
    for key in ("u", "eta", "d_ee", "status"):
        np.testing.assert_array_equal(fast.records[key], slow.records[key])


def _config(tmp_path: Path, task: dict) -> Path:
    data = yaml.safe_load(PANDA.read_text())
    data["task"] = task
    p = tmp_path / "panda_task.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_configured_waypoints_are_reached(hri_cli, tmp_path, world):
    points = [[0.35, 0.05, 0.52], [0.33, -0.05, 0.45]]  # m, panda_link0
    cfg = _config(tmp_path, {"type": "waypoints", "waypoints": points, "tolerance": 0.005})
    out = tmp_path / "out"
    code, _, err = hri_cli("replay", LOG, "--config", cfg, "--no-avoidance", "--end", "2",
                           "--no-figures", "-o", out, "--json")
    assert code == 0, err
    m = json.loads((out / "metrics.json").read_text())
    (run,) = m["runs"].values()
    assert run["task_completed"] and run["waypoints"]["reached"] == 2
    # independently: pybullet's grasp target where the replay says each was reached,
    # and at the end (the fixture's log starts at t = 0)
    r = replay_log(LOG, config.load(cfg), ReplayOptions(avoidance=False, end=2.0))
    for point, t in zip(points, run["waypoints"]["times_s"], strict=True):
        k = round(t / r.dt)
        assert np.linalg.norm(world.tip_position(r.joint_names, r.q[k]) - point) < 0.0055
    assert np.linalg.norm(world.tip_position(r.joint_names, r.q[-1]) - points[-1]) < 0.005


@pytest.mark.parametrize("task, key", [
    ({"type": "waypoints", "waypoints": [[0.3, 0.0]]}, "task.waypoints[0]"),
    ({"type": "circle"}, "task.circle.center"),
    ({"type": "spiral"}, "task.type"),
    ({"avoidance": ["links", "elbow"]}, "task.avoidance[1]"),
])
def test_a_bad_task_section_is_one_line_exit_2(hri_cli, tmp_path, task, key):
    cfg = _config(tmp_path, task)
    code, _, err = hri_cli("replay", LOG, "--config", cfg, "-o", tmp_path / "o")
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "panda_task.yaml" in lines[0], err
    assert not (tmp_path / "o").exists()


def test_task_order_option_configuration_log_regulation():
    """auto: the configuration's section, else the log's, else the regulation;
    from-log: the log's or an error; a type: configured, else logged, else ours —
    each with its source."""
    from hri_tools.config import TaskConfig
    from hri_tools.replay.tasks import TaskError, resolve_task

    p0 = np.array([0.3, 0.0, 0.5])
    mine = TaskConfig(type="waypoints", waypoints=[[0.3, 0.1, 0.5]])
    logged = {"task": json.dumps({"type": "circle", "circle": {"center": [0, 0, 1],
                                  "radius": 0.1, "normal": [1, 0, 0], "period": 5}})}
    task, source = resolve_task("auto", {}, "x", p0)
    assert (task["type"], source) == ("regulation", "default")
    task, source = resolve_task("auto", {}, "x", p0, mine)
    assert (task["waypoints"], source) == ([[0.3, 0.1, 0.5]], "config")
    task, source = resolve_task("auto", logged, "x", p0, mine)
    assert (task["type"], source) == ("waypoints", "config")  # the user's section wins
    task, source = resolve_task("auto", logged, "x", p0, TaskConfig())
    assert (task["type"], source) == ("circle", "log")
    task, source = resolve_task("from-log", logged, "x", p0, mine)
    assert (task["type"], source) == ("circle", "log")
    with pytest.raises(TaskError, match="records no task"):
        resolve_task("from-log", {}, "x.mcap", p0, mine)
    assert resolve_task("waypoints", logged, "x", p0, mine) == \
        (configured := resolve_task("auto", {}, "x", p0, mine))
    assert configured.task["control"] == "position"
    task, source = resolve_task("circle", logged, "x", p0, mine)
    assert (task["circle"]["period"], source) == (5, "log")
    task, source = resolve_task("regulation", logged, "x", p0, mine)
    assert (task["control"], source) == ("pose", "option")


def test_held_fingers_are_repelled_with_the_hand():
    """The Panda's finger segments (joints no chain commands) ride on panda_hand at the
    fingers' opening; the stand-in's other arm (another chain's joints) is left alone."""
    from hri_tools.control.link_repulsion import LinkSegments, held_segments
    from hri_tools.robot import load_robot

    cfg = config.load(PANDA)
    model = load_robot(cfg.robot)
    chain = model.chain("arm")
    q = np.array([0.1, -0.7, 0.2, -2.2, 0.1, 1.5, 0.6, 0.03, 0.01])
    held = held_segments(model, chain, cfg.robot.segments, q)
    fingers = [n for n in cfg.robot.segments if "finger" in n]
    assert fingers and all(held[n].link == held[n].end == "panda_hand" for n in fingers)
    poses = model.link_poses(q)
    hand = chain.link_pose(q[model.chain_indices("arm")], "panda_hand")
    for n in fingers:
        s, h = cfg.robot.segments[n], held[n]
        T = poses[s.link]
        want = T[:3, :3] @ np.array(s.offset) + T[:3, 3]
        np.testing.assert_allclose(hand[:3, :3] @ np.array(h.offset) + hand[:3, 3], want,
                                   atol=1e-12)
    assert set(fingers) <= set(LinkSegments(chain, held, 0.6, 0.05).names)
    assert not set(fingers) & set(LinkSegments(chain, cfg.robot.segments, 0.6, 0.05).names)
    dia10 = load_robot()
    table = config.Config().robot.segments
    assert held_segments(dia10, dia10.chain("arm_left"), table, np.zeros(dia10.n)) == table


def test_the_xarm6_too(tmp_path):
    """A 6-joint arm whose root is a 'world' link: a log recorded here (urdf_log), the
    profile fitted here; avoidance keeps the arm farther (the replay's own truth)."""
    from hri_tools.robot import load_urdf
    from hri_tools.robot.profile import profile_dict
    from hri_tools.robot.shape_fit import fit_robot
    from hri_tools.sim.urdf_log import CameraSpec, SphereObstacle, record_urdf_log

    urdf = str(Path(pybullet_data.getDataPath()) / "xarm" / "xarm6_robot.urdf")
    cfg = config.from_dict({"robot": profile_dict(fit_robot(urdf), load_urdf(urdf)),
                            "task": {"type": "regulation", "control": "position"}})
    q = np.array([0.0, -0.3, -0.6, 0.0, 0.9, 0.0])
    sphere = SphereObstacle(start=(0.75, 0.2, 0.55), velocity=(-0.13, -0.07, -0.03),
                            radius=0.05)
    log = tmp_path / "xarm.mcap"
    record_urdf_log(cfg, log, q=q, obstacles=[sphere], duration_s=2.5,
                    camera=CameraSpec(resolution=(160, 120), rate_hz=10.0))
    runs = {av: replay_log(log, cfg, ReplayOptions(avoidance=av)) for av in (True, False)}
    assert runs[True].q.shape[1] == 6 and runs[True].chain == "arm"
    best = {av: float(r.truth_min_robot.min()) for av, r in runs.items()}
    assert best[True] > best[False] + 0.005, best
