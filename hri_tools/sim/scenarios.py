"""Scenarios: YAML files shipped in ``hri_tools/sim/scenarios/`` (Table 3.1's six
simulations, the three experiments of §4.4, and a calibration run).

A scenario holds the start configuration ``q0`` (all 15 joints), the task the
controller will be given (``task``: a plain mapping, recorded in the log
metadata), the scripted motion ``hri record`` plays without the controller
(``motion``), the obstacles (point spheres and operators), the static world and
optionally the camera placement. See ``docs/simulation.md`` for every field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.config import SensorConfig
from hri_tools.robot import RobotError, RobotModel
from hri_tools.sim._fields import mapping, num, string, vec
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.motion import (
    CartesianMotion,
    CircleReference,
    HoldMotion,
    HoldReference,
    JointKeyframes,
    Motion,
    WaypointReference,
)
from hri_tools.sim.obstacles import (
    PointObstacle,
    WorldSpec,
    point_obstacle_from_dict,
    world_from_dict,
)
from hri_tools.sim.operator import Operator, operator_from_dict
from hri_tools.sim.plant import MODES

Array = NDArray[np.float64]

TASKS = ("regulation", "waypoints", "circle")
CONTROLS = ("position", "pose")
AVOIDANCE = ("links", "ee")
MOTIONS = ("task", "hold", "keyframes")
_KEYS = {"name", "description", "source", "duration", "chain", "q0", "p0", "task", "motion",
         "obstacles", "world", "camera", "plant"}


@dataclass(frozen=True)
class Scenario:
    """A parsed scenario file."""

    name: str
    description: str
    source: str
    duration: float
    chain: str
    q0: dict[str, float]
    p0: Array | None
    task: dict[str, Any]
    motion: dict[str, Any]
    obstacles: list[dict[str, Any]]
    world: WorldSpec = field(default_factory=WorldSpec)
    camera: dict[str, list[float]] | None = None
    plant_mode: str = "inner_loop"
    origin: str = ""  # where it was read from (file, or "scenario NAME")

    def q0_vector(self, model: RobotModel) -> Array:
        """``q0`` as a 15-vector in the model's joint order."""
        where = self.origin or self.name
        unknown = sorted(set(self.q0) - set(model.joint_names))
        if unknown:
            raise ScenarioError(f"{where}: q0.{unknown[0]}: not a joint of {model.name}")
        try:
            return model.q_from_mapping(self.q0)
        except RobotError as exc:
            raise ScenarioError(f"{where}: q0: {exc}") from None

    def build_obstacles(self) -> list[PointObstacle | Operator]:
        """Fresh obstacle objects (not yet in a pybullet world), in label order."""
        out: list[PointObstacle | Operator] = []
        for i, d in enumerate(self.obstacles):
            where = f"{self.name}: obstacles[{i}]"
            if d.get("kind", "sphere") == "operator":
                out.append(operator_from_dict(d, where))
            else:
                out.append(point_obstacle_from_dict(d, where))
        return out

    def sensor_config(self, base: SensorConfig | None = None) -> SensorConfig:
        """``base`` with this scenario's camera placement, if it sets one."""
        import dataclasses

        base = base if base is not None else SensorConfig()
        if not self.camera:
            return base
        return dataclasses.replace(base, **{k: list(v) for k, v in self.camera.items()})

    def reference(self) -> WaypointReference | CircleReference | HoldReference:
        """The task's Cartesian reference p_d(t) (what the scripted motion follows)."""
        t = self.task
        start = self.p0 if self.p0 is not None else np.zeros(3)
        if t["type"] == "waypoints":
            return WaypointReference(start, np.array(t["waypoints"], dtype=float),
                                     float(self.motion.get("speed", 0.1)),
                                     float(self.motion.get("hold", 1.0)))
        if t["type"] == "circle":
            c = t["circle"]
            return CircleReference(np.array(c["center"], float), start,
                                   np.array(c["normal"], float), float(c["period"]))
        return HoldReference(start)

    def build_motion(self, model: RobotModel) -> Motion:
        """The scripted robot motion of this scenario."""
        q0 = self.q0_vector(model)
        kind = self.motion["type"]
        if kind == "hold":
            return HoldMotion(model.n)
        if kind == "task":
            return CartesianMotion(model, self.chain, self.reference(), q0,
                                   hold_orientation=self.task["control"] == "pose")
        idx = model.chain_indices(self.chain)
        move = float(self.motion.get("move", 1.0))
        pause = float(self.motion.get("pause", 1.0))
        start = float(self.motion.get("start", pause))
        fraction = float(self.motion.get("speed_fraction", 0.5))
        times, qs = [0.0, start], [q0, q0]
        for qc in self.motion["poses"]:
            q = qs[-1].copy()
            q[idx] = qc
            dq = np.abs(q - qs[-1])
            # each joint's min-jerk peak (1.875 × mean speed) within fraction × its limit
            span = max(move, float(np.max(1.875 * dq / (fraction * model.velocity))))
            times += [times[-1] + span, times[-1] + span + pause]
            qs += [q, q]
        return JointKeyframes(np.array(times), np.array(qs))

    def summary(self) -> dict[str, Any]:
        """Name, description, duration, task, obstacle count and kinds (for listings)."""
        kinds = [d.get("kind", "sphere") for d in self.obstacles]
        return {"name": self.name, "description": self.description, "source": self.source,
                "duration": self.duration, "task": self.task["type"],
                "control": self.task["control"], "avoidance": list(self.task["avoidance"]),
                "motion": self.motion["type"],
                "obstacles": len(kinds), "operators": kinds.count("operator")}


def _task(d: Any, where: str, p0: Array | None) -> dict[str, Any]:
    d = mapping(d, where, {"type", "control", "avoidance", "waypoints", "tolerance", "circle",
                           "switch_on_obstacle", "hold"}, {"type", "control"})
    out: dict[str, Any] = {"type": string(d["type"], f"{where}.type", TASKS),
                           "control": string(d["control"], f"{where}.control", CONTROLS)}
    av = d.get("avoidance", list(AVOIDANCE))
    if not isinstance(av, list) or any(a not in AVOIDANCE for a in av):
        raise ScenarioError(f"{where}.avoidance: expected a list of {', '.join(AVOIDANCE)}")
    out["avoidance"] = list(av)
    if "tolerance" in d:
        out["tolerance"] = num(d["tolerance"], f"{where}.tolerance", positive=True)
    if "hold" in d:  # s: each reached waypoint is held this long before the next
        out["hold"] = num(d["hold"], f"{where}.hold", non_negative=True)
    if "switch_on_obstacle" in d:
        if not isinstance(d["switch_on_obstacle"], bool):
            raise ScenarioError(f"{where}.switch_on_obstacle: expected true or false")
        out["switch_on_obstacle"] = d["switch_on_obstacle"]
    if out["type"] == "waypoints":
        wps = d.get("waypoints")
        if not isinstance(wps, list) or len(wps) < 1:
            raise ScenarioError(f"{where}.waypoints: expected a list of points")
        out["waypoints"] = [vec(w, f"{where}.waypoints[{i}]").tolist() for i, w in
                            enumerate(wps)]
    if out["type"] == "circle":
        c = mapping(d.get("circle"), f"{where}.circle", {"center", "radius", "normal", "period"},
                    {"center", "radius", "normal", "period"})
        circle = {"center": vec(c["center"], f"{where}.circle.center").tolist(),
                  "radius": num(c["radius"], f"{where}.circle.radius", positive=True),
                  "normal": vec(c["normal"], f"{where}.circle.normal").tolist(),
                  "period": num(c["period"], f"{where}.circle.period", positive=True)}
        if p0 is not None:
            n = np.array(circle["normal"]) / np.linalg.norm(circle["normal"])
            r = p0 - np.array(circle["center"])
            if abs(np.dot(r, n)) > 1e-3 or abs(np.linalg.norm(r) - circle["radius"]) > 1e-3:
                raise ScenarioError(f"{where}.circle: p0 must lie on the circle (in its plane, "
                                    f"at the radius from its centre)")
        out["circle"] = circle
    return out


def _motion(d: Any, where: str, n_chain: int) -> dict[str, Any]:
    d = mapping(d if d is not None else {"type": "task"}, where,
                {"type", "speed", "hold", "move", "pause", "start", "speed_fraction", "poses",
                 "targets"},
                {"type"})
    out = dict(d)
    out["type"] = string(d["type"], f"{where}.type", MOTIONS)
    for key in ("speed", "move"):
        if key in d:
            out[key] = num(d[key], f"{where}.{key}", positive=True)
    if "speed_fraction" in d:
        out["speed_fraction"] = num(d["speed_fraction"], f"{where}.speed_fraction", positive=True)
        if out["speed_fraction"] > 1:
            raise ScenarioError(f"{where}.speed_fraction: must be at most 1")
    for key in ("hold", "pause", "start"):
        if key in d:
            out[key] = num(d[key], f"{where}.{key}", non_negative=True)
    if out["type"] == "keyframes":
        poses = d.get("poses")
        if not isinstance(poses, list) or not poses:
            raise ScenarioError(f"{where}.poses: expected a list of joint vectors")
        out["poses"] = [vec(q, f"{where}.poses[{i}]", n_chain).tolist() for i, q in
                        enumerate(poses)]
        targets = d.get("targets")
        if targets is not None:
            if not isinstance(targets, list) or len(targets) != len(poses):
                raise ScenarioError(f"{where}.targets: expected one point per pose")
            out["targets"] = [vec(p, f"{where}.targets[{i}]").tolist() for i, p in
                              enumerate(targets)]
    return out


def parse_scenario(data: Any, source: str) -> Scenario:
    """Validate a scenario mapping (``source`` names it in errors)."""
    d = mapping(data, source, _KEYS, {"name", "duration", "q0", "task"})
    name = string(d["name"], f"{source}: name")
    q0 = mapping(d["q0"], f"{source}: q0", set(d["q0"]) if isinstance(d["q0"], dict) else set())
    q0f = {str(k): num(v, f"{source}: q0.{k}") for k, v in q0.items()}
    p0 = vec(d["p0"], f"{source}: p0") if "p0" in d else None
    chain = string(d.get("chain", "arm_left"), f"{source}: chain")
    task = _task(d["task"], f"{source}: task", p0)
    motion = _motion(d.get("motion"), f"{source}: motion", 8)
    if motion["type"] == "task" and p0 is None and task["type"] != "regulation":
        raise ScenarioError(f"{source}: p0: needed for a scripted '{task['type']}' motion")
    obstacles = d.get("obstacles") or []
    if not isinstance(obstacles, list):
        raise ScenarioError(f"{source}: obstacles: expected a list")
    camera = None
    if d.get("camera") is not None:
        cam = mapping(d["camera"], f"{source}: camera", {"position", "look_at"})
        camera = {k: vec(v, f"{source}: camera.{k}").tolist() for k, v in cam.items()}
    plant = mapping(d.get("plant") or {}, f"{source}: plant", {"mode"})
    mode = string(plant.get("mode", "inner_loop"), f"{source}: plant.mode", MODES)
    sc = Scenario(name, str(d.get("description", "")), str(d.get("source", "")),
                  num(d["duration"], f"{source}: duration", positive=True), chain, q0f, p0, task,
                  motion, list(obstacles), world_from_dict(d.get("world"), f"{source}: world"),
                  camera, mode, source)
    sc.build_obstacles()  # validates every obstacle now
    return sc


def _bundled() -> dict[str, Any]:
    root = resources.files("hri_tools.sim") / "scenarios"
    return {p.name[:-5]: p for p in root.iterdir() if p.name.endswith(".yaml")}


def scenario_names() -> list[str]:
    """Names of the bundled scenarios, sorted."""
    order = {n: i for i, n in enumerate(["calibration", "exp1", "exp2", "exp3", "sim1", "sim2",
                                         "sim3", "sim4", "sim5", "sim6"])}
    return sorted(_bundled(), key=lambda n: (order.get(n, 99), n))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A bundled scenario by name (``sim1``, ``exp2``, ``calibration``, ...) or a YAML file."""
    from hri_tools import yaml_io
    from hri_tools.errors import short

    bundled = _bundled()
    key = str(name_or_path)
    if key in bundled:
        text, source = bundled[key].read_text(), f"scenario {key}"
    else:
        p = Path(key)
        if not (p.suffix in (".yaml", ".yml") and p.exists()):
            raise ScenarioError(f"unknown scenario {short(key)} (bundled: "
                                f"{', '.join(scenario_names())}; or give a .yaml file)")
        source = str(p)
        try:
            text = yaml_io.read_text(p)
        except yaml_io.YamlError as exc:
            raise ScenarioError(str(exc)) from None
    try:  # no aliases, bounded depth (yaml_io)
        data = yaml_io.loads(text, source=source)
    except yaml_io.YamlError as exc:
        raise ScenarioError(str(exc)) from None
    return parse_scenario(data, source)


def list_scenarios() -> list[Scenario]:
    """Every bundled scenario, parsed."""
    return [load_scenario(n) for n in scenario_names()]
