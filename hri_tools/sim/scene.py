"""A scene: the plant, the static background, the obstacles and the Kinect in one
pybullet world, advanced together on the plant's clock."""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.config import SensorConfig
from hri_tools.robot import RobotModel
from hri_tools.sim._bullet import Bullet
from hri_tools.sim.kinect import Kinect, KinectFrame, seg_key
from hri_tools.sim.obstacles import PointObstacle, WorldSpec
from hri_tools.sim.operator import Operator
from hri_tools.sim.plant import Distances, LeastDistances, Plant
from hri_tools.sim.plant_step import StepInfo

Array = NDArray[np.float64]
Obstacle = PointObstacle | Operator

OBSTACLE_LABEL0 = 1000


class Scene:
    """Robot, background, obstacles (label 1000 + k, in list order) and a Kinect.

    ``seed`` feeds independent streams to the Kinect noise and the encoder
    noise, so the same seed gives the same images and joint states. ``mode``
    and ``dynamics`` choose the plant (:class:`~hri_tools.sim.plant.Plant`).

    Obstacles and pybullet's copy of the robot state are moved lazily, only before
    pybullet is read (:meth:`sync`): by a render (:meth:`capture`), by a ground-truth
    pair left to pybullet, and whenever :attr:`bullet` is fetched; not every
    :meth:`step`, nor for the compiled ground truth (:meth:`closest_distances`), which
    takes the obstacles' poses from the obstacles themselves.
    """

    def __init__(self, obstacles: Sequence[Obstacle] = (), *, world: WorldSpec | None = None,
                 sensor: SensorConfig | None = None, resolution: tuple[int, int] = (320, 240),
                 mode: str = "inner_loop", dt: float = 1.0 / 500.0, seed: int = 0,
                 noise: bool = True, rgb: bool = True, model: RobotModel | None = None,
                 T_bd: ArrayLike | None = None, encoder_noise: float = 0.0,
                 dynamics: str = "pybullet") -> None:
        s_kinect, s_plant = np.random.SeedSequence(seed).spawn(2)
        self.plant = Plant(mode, dt, int(s_plant.generate_state(1)[0]), model=model,
                           encoder_noise=encoder_noise, dynamics=dynamics)
        bullet = self.plant.bullet
        self.world = world if world is not None else WorldSpec()
        self.background = self.world.build(bullet)
        self.obstacles = list(obstacles)
        names = [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            from hri_tools.sim.errors import ScenarioError

            raise ScenarioError(f"obstacle names must be unique, got {names}")
        for o in self.obstacles:
            self.plant.add_obstacle(o.name, o.build(bullet))
        self.kinect = Kinect(bullet, sensor, resolution,
                             seed=int(s_kinect.generate_state(1)[0]), noise=noise, rgb=rgb,
                             T_bd=T_bd)
        self.kinect.set_labels(self._label_table())
        self._synced_t: float | None = None  # pybullet's obstacles are at this time
        self._poses_t: float | None = None  # _poses are the obstacles' poses at this time
        self._poses = np.zeros((sum(len(o.bodies) for o in self.obstacles), 7))
        ends = np.cumsum([len(o.bodies) for o in self.obstacles], dtype=int)
        #: each obstacle's rows of ``_poses``
        self._rows = [slice(int(e) - len(o.bodies), int(e))
                      for o, e in zip(self.obstacles, ends, strict=True)]
        self._update_obstacles()
        self.plant.on_sync(self._update_obstacles)

    # ------------------------------------------------------------------ labels
    def _label_table(self) -> dict[int, int]:
        plant = self.plant
        table = {seg_key(plant.body, i): plant.link_label(n)
                 for n, i in plant.link_index.items()}
        for body in self.background:
            table[seg_key(body)] = 0
        for k, o in enumerate(self.obstacles):
            for body in o.bodies:
                table[seg_key(body)] = OBSTACLE_LABEL0 + k
        return table

    def labels(self) -> dict[int, str]:
        """Label id → name: robot links (index + 1) and obstacles (1000 + k)."""
        out = {i + 1: n for i, n in enumerate(self.plant.model.links)}
        out.update({OBSTACLE_LABEL0 + k: o.name for k, o in enumerate(self.obstacles)})
        return out

    @property
    def obstacle_names(self) -> list[str]:
        """Obstacle names in label order."""
        return [o.name for o in self.obstacles]

    # ------------------------------------------------------------------ time
    @property
    def t(self) -> float:
        """Simulated time (s)."""
        return self.plant.t

    @property
    def bullet(self) -> Bullet:
        """The pybullet client, its copy of the scene (robot and obstacles) brought up
        to date first (:meth:`sync`): fetch it for every read."""
        return self.plant.bullet

    def sync(self) -> None:
        """Bring pybullet's copy of the robot and of the obstacles to now (a no-op when
        it is): before reading pybullet through a kept handle."""
        self.plant.sync()

    def _body_poses(self) -> Array:
        """Every obstacle body's pose now (B, 7, as the obstacles set them in pybullet:
        position (m), (x, y, z, w) quaternion, base frame), computed once per time."""
        t = self.plant.t
        if t != self._poses_t:
            for o, rows in zip(self.obstacles, self._rows, strict=True):
                o.body_poses(t, self._poses[rows])
            self._poses_t = t
        return self._poses

    def _update_obstacles(self) -> None:
        """Move the obstacle bodies in pybullet to the plant's time (lazily: before
        pybullet is read, :meth:`sync`, not every step)."""
        t = self.plant.t
        if t != self._synced_t:
            poses = self._body_poses()
            for o, rows in zip(self.obstacles, self._rows, strict=True):
                o.move(poses[rows])
            self._synced_t = t

    def reset(self, q: ArrayLike) -> None:
        """Robot to ``q`` (n, every movable joint), clock to 0, obstacles to their start."""
        self.plant.reset(q)
        self._synced_t = None
        self._update_obstacles()

    def step(self, u: ArrayLike | tuple[str, ArrayLike]) -> StepInfo:
        """One plant period with command ``u`` (obstacles follow when next observed)."""
        return self.plant.step(u)

    # ------------------------------------------------------------------ ground truth
    def obstacle_poses(self) -> list[Array]:
        """Ground-truth obstacle poses (4×4, base frame) now, in label order."""
        return [o.pose(self.plant.t) for o in self.obstacles]

    def capture(self) -> KinectFrame:
        """A Kinect frame of the scene as it is now."""
        self.sync()
        return self.kinect.capture()

    def closest_distances(self, max_distance: float = 5.0) -> Distances:
        """Ground-truth link-obstacle distances now
        (:meth:`Plant.closest_distances <hri_tools.sim.plant.Plant.closest_distances>`,
        the obstacles placed from their own poses)."""
        return self.plant.closest_distances(max_distance, obstacle_poses=self._body_poses())

    def least_distances(self, links: Collection[str], max_distance: float = 5.0, *,
                        robot: bool = True) -> LeastDistances:
        """The least ground-truth distance now over every link (``robot``) and over
        ``links`` (:meth:`Plant.least_distances
        <hri_tools.sim.plant.Plant.least_distances>`, bit for bit the least of
        :meth:`closest_distances`)."""
        return self.plant.least_distances(links, max_distance, robot=robot,
                                          obstacle_poses=self._body_poses())

    def close(self) -> None:
        """Shut the physics server down."""
        self.plant.close()
