"""Table 3.1's simulations: the controller (hri_tools.control) on the pybullet
plant (hri_tools.sim), 500 Hz, with the scenario's point obstacles.

Each cycle reads the joint state, gives the controller the waist + arm angles
and the obstacle centres (point obstacles, "perfectly detected" as in the
dissertation's simulations), and applies u to the plant for one period. The
run ends at the scenario's duration or when the controller stops (singular
stop, invalid value).

The plant (:data:`PLANTS`): ``inner_loop`` (default) is the velocity loop of
Fig. 3.1 in closed form, θ̇_{k+1} = (1 − α) θ̇_k + α u_k with α = K dt = 0.5,
θ_{k+1} = θ_k + θ̇_{k+1} dt (``Plant(dynamics="analytic")``); ``pybullet`` is the
same loop through pybullet's inverse and forward dynamics (equal to rounding,
five times slower); ``kinematic`` is θ_{k+1} = θ_k + u_k dt (3.1).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.config import Config
from hri_tools.control import Controller, Reference, Terms
from hri_tools.control.record import stack
from hri_tools.errors import InputError
from hri_tools.replay import tasks
from hri_tools.robot import RobotModel, load_robot
from hri_tools.sim.obstacles import PointObstacle
from hri_tools.sim.paths import KeyframePath, StaticPath
from hri_tools.sim.scenarios import Scenario, load_scenario
from hri_tools.sim.scene import Scene

Array = NDArray[np.float64]

RATE_HZ = 500.0
TRUTH_EVERY = 25  # ground-truth distances every 25 cycles: 20 Hz

#: ``hri simulate --plant`` → (Plant mode, Plant dynamics)
PLANTS: dict[str, tuple[str, str]] = {
    "inner_loop": ("inner_loop", "analytic"),
    "pybullet": ("inner_loop", "pybullet"),
    "kinematic": ("kinematic", "analytic"),
}


class SimulateError(InputError):
    """A scenario cannot be simulated with the controller (wrong kind, no task)."""


@dataclass
class SimulationRun:
    """One run: the plant (a :data:`PLANTS` key), the stacked cycle records
    (:func:`hri_tools.control.record.stack`), the obstacle centres per cycle
    (T, K, 3), the ground-truth surface distance (pybullet collision geometry)
    between the controlled chain's links and the obstacles at 20 Hz, the
    controller's events, how it ended, and in how many cycles the plant had to
    scale the command further (``plant_scaled``; the controller already scales)."""

    scenario: str
    avoidance: bool
    terms: Terms
    plant: str
    control: str
    task: dict[str, Any]
    dt: float
    records: dict[str, np.ndarray]
    obstacles: list[str]
    obstacle_points: Array
    truth_t: Array
    truth_min: Array
    segment_names: tuple[str, ...]
    segment_radii: Array
    joint_names: tuple[str, ...]  # the chain's joints, the columns of u
    rho: float  # the controller's EE influence distance ρ (m)
    eta_lim: float  # the link influence clearance η_lim − link radius (m)
    v_max: float  # the controller's EE repulsion peak speed (m/s)
    switches: list[dict[str, float | bool]] = field(default_factory=list)
    waypoints: list[dict[str, float]] = field(default_factory=list)
    n_waypoints: int = 0
    stop: str = ""
    plant_scaled: int = 0


def reference_for(scenario: Scenario) -> Reference:
    """The controller's task reference from the scenario's ``task`` (§4 of the spec)."""
    if scenario.task["type"] != "waypoints" and scenario.p0 is None:
        raise SimulateError(f"{scenario.name}: a {scenario.task['type']} task needs p0")
    p0 = scenario.p0 if scenario.p0 is not None else np.zeros(3)
    return tasks.reference(scenario.task, np.asarray(p0, dtype=float))


def terms_for(scenario: Scenario, avoidance: bool) -> Terms:
    """Terms of Table 3.1's row: link repulsion if ``links`` is in the scenario's
    avoidance list, EE repulsion and Algorithm I if ``ee`` is; with ``avoidance``
    False neither field. The §3.4 switch is part of the task (the scenario's
    ``switch_on_obstacle``), the same in both runs, so that a comparison isolates
    the repulsive fields."""
    return tasks.terms(scenario.task, avoidance)


def obstacle_centres(obstacles: list[PointObstacle], steps: int, dt: float) -> Array:
    """Centres (steps, K, 3) of point obstacles at t = k dt, equal to the
    translations of ``Scene.obstacle_poses()`` at those times.

    Static paths are evaluated once, keyframe paths that hold their ends in one
    vectorised ``np.interp`` per axis (the same element-wise arithmetic), any
    other path at each time."""
    ts = np.arange(steps) * dt
    out = np.empty((steps, len(obstacles), 3))
    for j, o in enumerate(obstacles):
        path = o.path
        if isinstance(path, StaticPath):
            out[:, j] = path.position(0.0)
        elif isinstance(path, KeyframePath) and path.repeat == "hold":
            for i in range(3):
                out[:, j, i] = np.interp(ts, path.times, path.points[:, i])
        else:
            for k, t in enumerate(ts.tolist()):
                out[k, j] = path.position(t)
    return out


def plant_for(scenario: Scenario, plant: str | None) -> str:
    """The :data:`PLANTS` entry to use: ``plant``, or the scenario's plant mode
    (``inner_loop`` → the closed-form inner loop)."""
    name = plant if plant is not None else scenario.plant_mode
    if name not in PLANTS:
        raise SimulateError(f"simulate: plant {name!r} is not one of {', '.join(PLANTS)}")
    return name


def run_scenario(scenario: Scenario | str, *, avoidance: bool = True,
                 config: Config | None = None, robot: RobotModel | None = None,
                 duration: float | None = None, plant: str | None = None,
                 progress: Callable[[int, int], None] | None = None) -> SimulationRun:
    """Run ``scenario`` (a name or a parsed one) with or without avoidance on
    ``plant`` (a :data:`PLANTS` key; default: see :func:`plant_for`)."""
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    plant_name = plant_for(sc, plant)
    config = config if config is not None else Config()
    robot = robot if robot is not None else load_robot(config.robot)
    if sc.chain not in robot.chain_names:
        raise SimulateError(f"{sc.name}: unknown chain {sc.chain!r}")
    obstacles = sc.build_obstacles()
    kinds = [type(o).__name__ for o in obstacles if not isinstance(o, PointObstacle)]
    if kinds:
        raise SimulateError(f"{sc.name}: only point (sphere) obstacles can be simulated, got "
                            f"{', '.join(sorted(set(kinds)))}; replay a recorded log instead")
    cc = config.controller
    if cc.task != sc.task["control"]:
        import dataclasses

        cc = dataclasses.replace(cc, task=sc.task["control"])
    dt = 1.0 / RATE_HZ
    terms = terms_for(sc, avoidance)
    ctl = Controller(robot.chain(sc.chain), config.robot.segments, reference_for(sc), cc,
                     terms)
    mode, dynamics = PLANTS[plant_name]
    scene = Scene(obstacles, world=sc.world, mode=mode, dt=dt, model=robot, noise=False,
                  rgb=False, dynamics=dynamics)
    try:
        scene.reset(sc.q0_vector(robot))
        idx = robot.chain_indices(sc.chain)
        chain_links = set(robot.chain(sc.chain).link_names)
        steps = round((duration if duration is not None else sc.duration) * RATE_HZ)
        centres = obstacle_centres(obstacles, steps, dt)
        recs, truth_t, truth_min = [], [], []
        plant_scaled = 0
        plant_obj = scene.plant
        for k in range(steps):
            t = k * dt
            u, rec = ctl.step(plant_obj.q()[idx], centres[k], t, dt)
            recs.append(rec)
            if k % TRUTH_EVERY == 0 and len(obstacles):
                truth_t.append(t)  # the least of closest_distances over the chain's links
                truth_min.append(scene.least_distances(chain_links, robot=False).links)
            if ctl.stopped:
                break
            info = scene.step((sc.chain, u))
            plant_scaled += info.scale < 1.0 - 1e-9  # not the last bit of a u at the limit
            if progress is not None and (k % 500 == 0 or k == steps - 1):
                progress(k + 1, steps)
        if progress is not None:
            progress(steps, steps)
    finally:
        scene.close()
    ref = ctl.reference
    return SimulationRun(
        scenario=sc.name, avoidance=avoidance, terms=terms, plant=plant_name,
        control=sc.task["control"], task=dict(sc.task), dt=dt, records=stack(recs),
        obstacles=[o.name for o in obstacles], obstacle_points=centres[:len(recs)].copy(),
        truth_t=np.array(truth_t), truth_min=np.array(truth_min),
        segment_names=ctl.links.names, segment_radii=ctl.links.radii.copy(),
        joint_names=robot.chain(sc.chain).joint_names, rho=cc.rho, eta_lim=cc.eta_lim,
        v_max=cc.v_max,
        switches=[{"t": s.t, "tau": s.tau, "regulating": s.regulating, "distance": s.distance}
                  for s in ctl.switches],
        waypoints=[{"index": e.index, "t": e.t, "error": e.error}
                   for e in getattr(ref, "reached", [])],
        n_waypoints=len(getattr(ref, "points", [])), stop=ctl.stop_message,
        plant_scaled=int(plant_scaled))
