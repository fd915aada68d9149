"""The robot plant: the DIA10 stand-in (or the URDF of ``robot.urdf``) in pybullet,
driven by joint velocity commands.

Two modes:

- ``"inner_loop"`` (default): the high-gain joint velocity loop of Fig. 3.1. Each
  500 Hz cycle the loop asks for the joint acceleration ``K (u − θ̇)``. With
  ``K·dt = α ≤ 1`` the joint velocity follows ``θ̇_{k+1} = (1 − α) θ̇_k + α u_k``:
  it settles on ``u`` geometrically, without overshoot, so that ``θ̇ ≈ u`` as
  (3.1) assumes; the position follows ``θ_{k+1} = θ_k + θ̇_{k+1} dt``. Two
  ``dynamics`` produce it:

  - ``"pybullet"`` (default): the driver computes the torques by inverse
    dynamics (gravity, Coriolis and inertia included,
    ``calculateInverseDynamics``) and pybullet's forward dynamics integrates
    them (semi-implicit Euler, one step per period);
  - ``"analytic"``: the same recursion in closed form. Inverse then forward
    dynamics of the same model cancel, so the two agree to rounding (tested
    to 1e-9 rad, limits included); only the torques, never logged, are skipped.

- ``"kinematic"``: the plant of (3.1) integrated exactly, ``θ_{k+1} = θ_k + u_k dt``.

Limits are enforced as the robot controller would: a command over a velocity
limit is scaled as a whole (its direction kept); a joint is never commanded past
a position limit, and one that still reaches it is held there at zero velocity.

The state lives in numpy arrays. Unless pybullet integrates it, pybullet's copy
is written only before pybullet is read (:meth:`Plant.sync`): by a render through
``Scene.capture``, by the ground truth's pybullet reference or the pairs it leaves to
pybullet, and whenever :attr:`Plant.bullet` is fetched. A step costs a few
microseconds, and the compiled ground truth reads nothing from pybullet.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.robot import URDF_PATH, RobotModel, load_robot
from hri_tools.sim._bullet import Bullet, body_links, quiet
from hri_tools.sim.errors import CommandError, SimError
from hri_tools.sim.plant_kernels import _advance, _limit
from hri_tools.sim.plant_step import ClosedFormStep, StepInfo, step_chain
from hri_tools.sim.truth_distance import Distances, robot_primitives
from hri_tools.sim.truth_query import CompiledDistances, LeastDistances

Array = NDArray[np.float64]

MODES = ("inner_loop", "kinematic")
DYNAMICS = ("pybullet", "analytic")
DISTANCE_METHODS = ("compiled", "pybullet")


class Plant:
    """The model's robot (its URDF; the stand-in by default) in a pybullet DIRECT
    server (fixed base, gravity on).

    ``dt`` is the control period (default 1/500 s, the DIA10's inner loop rate);
    ``gain`` the inner velocity loop's K (1/s, ``gain·dt ≤ 1``); ``dynamics``
    how the inner loop is integrated (``"pybullet"`` or ``"analytic"``, see the
    module docstring; ignored in kinematic mode). ``seed`` and
    ``encoder_noise`` (rad, standard deviation) make :meth:`measure` noisy; the
    true state is always :meth:`q` / :meth:`qdot`.
    """

    def __init__(self, mode: str = "inner_loop", dt: float = 1.0 / 500.0,
                 seed: int | None = None, *, model: RobotModel | None = None,
                 gain: float = 250.0, encoder_noise: float = 0.0,
                 bullet: Bullet | None = None, dynamics: str = "pybullet") -> None:
        if mode not in MODES:
            raise CommandError(f"plant mode {mode!r} is not one of {', '.join(MODES)}")
        if dynamics not in DYNAMICS:
            raise CommandError(f"plant dynamics {dynamics!r} is not one of "
                               f"{', '.join(DYNAMICS)}")
        if not dt > 0:
            raise CommandError(f"plant dt must be positive, got {dt!r}")
        if mode == "inner_loop" and not 0 < gain * dt <= 1.0:
            raise CommandError(f"inner loop gain {gain} 1/s with dt {dt} s: gain·dt must be "
                               "in (0, 1]")
        self.mode = mode
        self.dynamics = dynamics
        # pybullet integrates the state only for the inner loop through its dynamics
        self._lazy = mode == "kinematic" or dynamics == "analytic"
        self._dirty = False
        self.dt = float(dt)
        self.dt_ns = round(dt * 1e9)
        self.gain = float(gain)
        self.alpha = 1.0 if mode == "kinematic" else self.gain * self.dt
        self.encoder_noise = float(encoder_noise)
        self._rng = np.random.default_rng(seed)
        self.model = model if model is not None else load_robot()
        m = self.model
        self._lower, self._upper, self._vmax = (np.ascontiguousarray(a, dtype=float)
                                                for a in (m.lower, m.upper, m.velocity))
        self._chain_idx: dict[str, NDArray[np.int64]] = {}
        self._bullet = bullet if bullet is not None else Bullet()
        #: called by :meth:`sync` after the robot (a scene moves its obstacles)
        self._on_sync: list[Callable[[], None]] = []
        p, cid = self._bullet.p, self._bullet.cid
        self._p, self._cid = p, cid
        urdf = self.model.config.urdf or str(URDF_PATH)
        self.urdf = str(urdf)
        with quiet():  # cylinders as Bullet's cylinders, not as convex hulls of them
            self.body = p.loadURDF(self.urdf, useFixedBase=True,
                                   flags=p.URDF_USE_IMPLICIT_CYLINDER, physicsClientId=cid)
        if self.body < 0:  # pragma: no cover
            raise SimError(f"pybullet could not load {urdf}")
        p.setGravity(0, 0, -9.81, physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSubSteps=1, physicsClientId=cid)
        links = body_links(self._bullet, self.body, self.model)
        self.link_index, self._idx, self.collision_links = links
        for i in range(-1, p.getNumJoints(self.body, physicsClientId=cid)):
            p.changeDynamics(self.body, i, linearDamping=0.0, angularDamping=0.0,
                             jointDamping=0.0, physicsClientId=cid)
        # the inner loop commands torques: switch pybullet's default joint motors off
        p.setJointMotorControlArray(self.body, self._idx, p.VELOCITY_CONTROL,
                                    forces=[0.0] * self.model.n, physicsClientId=cid)
        self._obstacles: list[tuple[str, list[int]]] = []
        self._truth: CompiledDistances | None = None
        self._q = np.zeros(self.model.n)
        self._qdot = np.zeros(self.model.n)
        self.steps = 0
        self.reset(np.zeros(self.model.n))

    # ------------------------------------------------------------------ set-up
    def link_label(self, name: str) -> int:
        """Ground-truth label of robot link ``name``: its index in ``model.links`` + 1."""
        return self.model.links.index(name) + 1

    def add_obstacle(self, name: str, bodies: list[int]) -> None:
        """Register pybullet bodies forming obstacle ``name`` (for :meth:`closest_distances`)."""
        self._obstacles.append((name, list(bodies)))
        if self._truth is not None:
            self._truth.set_obstacles(self._obstacles)

    @property
    def obstacle_names(self) -> tuple[str, ...]:
        """Registered obstacles, in order."""
        return tuple(n for n, _ in self._obstacles)

    # ------------------------------------------------------------------ state
    @property
    def t(self) -> float:
        """Simulated time (s)."""
        return self.steps * self.dt

    @property
    def t_ns(self) -> int:
        """Simulated time (integer ns, exact)."""
        return self.steps * self.dt_ns

    def q(self) -> Array:
        """Joint positions (n = ``model.n``, rad or m), in ``model.joint_names`` order."""
        return self._q.copy()

    def qdot(self) -> Array:
        """Joint velocities (n, rad/s or m/s)."""
        return self._qdot.copy()

    def measure(self) -> tuple[Array, Array]:
        """Joint positions as the encoders report them (plus ``encoder_noise``) and velocities."""
        q = self._q.copy()
        if self.encoder_noise > 0:
            q += self._rng.normal(0.0, self.encoder_noise, q.shape)
        return q, self._qdot.copy()

    def reset(self, q: ArrayLike, qdot: ArrayLike | None = None, t: float = 0.0) -> None:
        """Put the robot at ``q`` (n) with velocity ``qdot`` (default 0) and set the clock."""
        q = self.model.check_q(q)
        bad = [n for n, v, lo, hi in zip(self.model.joint_names, q, self.model.lower,
                                         self.model.upper, strict=True) if not lo <= v <= hi]
        if bad:
            raise CommandError(f"start configuration outside the limits of {', '.join(bad)}")
        qd = np.zeros_like(q) if qdot is None else self.model.check_q(qdot)
        self._write_state(q, qd)
        self.steps = round(t / self.dt)

    def _write_state(self, q: Array, qd: Array) -> None:
        self._q = q.astype(float).copy()
        self._qdot = qd.astype(float).copy()
        self._dirty = True
        if not self._lazy:
            self._write_joints()

    @property
    def bullet(self) -> Bullet:
        """The pybullet client, its copy of the scene brought up to date first
        (:meth:`sync`): fetch it for every read (a handle kept from before a step
        sees the old state until :meth:`sync`)."""
        self.sync()
        return self._bullet

    def on_sync(self, callback: Callable[[], None]) -> None:
        """Have :meth:`sync` call ``callback`` after writing the robot (a scene moves
        its obstacles into pybullet there)."""
        self._on_sync.append(callback)

    def sync(self) -> None:
        """Bring pybullet's copy of the joint state (and of whatever :meth:`on_sync`
        registered) up to date (a no-op when it is).

        Needed only before pybullet is read: a render (``Scene.capture``), the
        pybullet distances (:meth:`closest_distances` calls it when it reads
        pybullet), :attr:`bullet`; code that reads pybullet through a kept handle
        calls it first.
        """
        self._write_joints()
        for callback in self._on_sync:
            callback()

    def _write_joints(self) -> None:
        """pybullet's joint state from the arrays, if they changed since."""
        if self._dirty:
            self._p.resetJointStatesMultiDof(
                self.body, self._idx, [[float(v)] for v in self._q],
                [[float(v)] for v in self._qdot], physicsClientId=self._cid)
            self._dirty = False

    def _read_state(self) -> None:
        states = self._p.getJointStates(self.body, self._idx, physicsClientId=self._cid)
        self._q = np.array([s[0] for s in states])
        self._qdot = np.array([s[1] for s in states])

    # ------------------------------------------------------------------ stepping
    def full_command(self, u: ArrayLike | tuple[str, ArrayLike]) -> Array:
        """An n-vector from ``u`` (n) or ``(chain, u_chain)`` (other joints get 0)."""
        if isinstance(u, tuple):
            idx, uc = self._chain_command(u)
            full = np.zeros(self.model.n)
            full[idx] = uc
        else:
            full = np.asarray(u, dtype=float).reshape(-1)
            if full.shape[0] != self.model.n:
                raise CommandError(f"command: expected {self.model.n} joint velocities, got "
                                   f"{full.shape[0]}")
        if not math.isfinite(float(full.sum())) and not np.all(np.isfinite(full)):
            raise CommandError("command: joint velocities must be finite")
        return np.ascontiguousarray(full)

    def step(self, u: ArrayLike | tuple[str, ArrayLike]) -> StepInfo:
        """Apply joint velocity command ``u`` for one period ``dt``, eq. (3.1)."""
        m = self.model
        n = m.n
        u_cmd = np.empty(n)
        cut = np.empty(n, dtype=np.bool_)
        if self._lazy and isinstance(u, tuple):  # the closed loop's case, compiled
            return self._step_chain(u, u_cmd, cut)
        scale = _limit(self.full_command(u), self._q, self._qdot, self._lower, self._upper,
                       self._vmax, self.dt, self.alpha, u_cmd, cut)
        if self._lazy:
            q, qd = self._q.copy(), self._qdot.copy()
            hit = np.empty(n, dtype=np.bool_)
            _advance(q, qd, u_cmd, self._lower, self._upper, self._vmax, self.dt, self.alpha,
                     self.mode == "kinematic", hit)
            self._q, self._qdot = q, qd
            self._dirty = True
        else:
            p, cid = self._p, self._cid
            acc = self.gain * (u_cmd - self._qdot)
            tau = p.calculateInverseDynamics(self.body, self._q.tolist(), self._qdot.tolist(),
                                             acc.tolist(), physicsClientId=cid)
            p.setJointMotorControlArray(self.body, self._idx, p.TORQUE_CONTROL,
                                        forces=list(tau), physicsClientId=cid)
            p.stepSimulation(physicsClientId=cid)
            self._read_state()
            q_clamped = np.clip(self._q, m.lower, m.upper)
            hit = q_clamped != self._q
            speeding = np.abs(self._qdot) > m.velocity
            if np.any(hit) or np.any(speeding):
                qd = np.clip(self._qdot, -m.velocity, m.velocity)
                qd[hit] = 0.0
                self._write_state(q_clamped, qd)
        self.steps += 1
        either = cut | hit
        stopped = (tuple(m.joint_names[i] for i in np.flatnonzero(either)) if either.any()
                   else ())
        return StepInfo(u_cmd, scale, stopped)

    def _chain_command(self, u: tuple[str, ArrayLike]) -> tuple[NDArray[np.intp], Array]:
        """The joint indices of ``(chain, u_chain)`` and u_chain as a checked vector."""
        chain, uc = u
        idx = self._chain_idx.get(chain)
        if idx is None:
            idx = self._chain_idx[chain] = self.model.chain_indices(chain)
        uc = np.ascontiguousarray(uc, dtype=float).reshape(-1)
        if uc.shape[0] != idx.shape[0]:
            raise CommandError(f"command for chain {chain}: expected {idx.shape[0]} values, "
                               f"got {uc.shape[0]}")
        return idx, uc

    def _step_chain(self, u: tuple[str, ArrayLike], u_cmd: Array, cut: NDArray[np.bool_]
                    ) -> StepInfo:
        """:meth:`step` for ``(chain, u_chain)`` with the closed-form inner loop."""
        idx, uc = self._chain_command(u)
        q, qd = self._q.copy(), self._qdot.copy()
        hit = np.empty(q.shape[0], dtype=np.bool_)
        scale, finite, either = step_chain(uc, idx, q, qd, self._lower, self._upper,
                                           self._vmax, self.dt, self.alpha,
                                           self.mode == "kinematic", u_cmd, cut, hit)
        if not finite:
            raise CommandError("command: joint velocities must be finite")
        self._q, self._qdot = q, qd
        self._dirty = True
        self.steps += 1
        stopped = (tuple(self.model.joint_names[i] for i in np.flatnonzero(cut | hit))
                   if either else ())
        return StepInfo(u_cmd, scale, stopped)

    def closed_form(self) -> ClosedFormStep | None:
        """The closed-form step, for a compiled loop that steps the state itself
        (:meth:`state` in, :meth:`set_state` out), or None when pybullet's dynamics
        integrate the state."""
        if not self._lazy:
            return None
        return ClosedFormStep(self._lower, self._upper, self._vmax, self.dt, self.alpha,
                              self.mode == "kinematic")

    def state(self) -> tuple[Array, Array]:
        """Copies of (θ, θ̇) (n each)."""
        return self._q.copy(), self._qdot.copy()

    def set_state(self, q: Array, qdot: Array, steps: int) -> None:
        """The state after ``steps`` closed-form periods run elsewhere (:meth:`closed_form`)."""
        if not self._lazy:
            raise SimError("set_state: pybullet's dynamics integrate this plant's state")
        self._q, self._qdot = q, qdot
        self._dirty = True
        self.steps += int(steps)

    # ------------------------------------------------------------------ distances
    def closest_distances(self, max_distance: float = 5.0, *, method: str = "compiled",
                          obstacle_poses: Array | None = None) -> Distances:
        """Distance (m) from every colliding robot link to every registered obstacle
        within ``max_distance`` (m), closest points in the base frame.

        ``method``: ``"compiled"`` (default), exact between the collision primitives
        in one compiled call (:mod:`hri_tools.sim.truth_distance`; pybullet for the
        pairs it leaves to it: overlapping cores, other shapes); ``"pybullet"``, the
        reference: ``getClosestPoints`` on every link × obstacle body.
        ``obstacle_poses`` (B, 7: position (m) and (x, y, z, w) quaternion, base frame,
        as set in pybullet) of the first B registered obstacle bodies, in order: where
        they are, for the compiled path (a scene knows its obstacles'); the others,
        all when None, are read from pybullet. pybullet's copy is synced
        (:meth:`sync`) before it is read, and only then."""
        truth = self._method(method)
        if method == "pybullet":
            return truth.reference(max_distance)
        return truth.closest(self.model.link_pose_array(self._q), max_distance, obstacle_poses)

    def least_distances(self, links: Collection[str], max_distance: float = 5.0, *,
                        method: str = "compiled", obstacle_poses: Array | None = None,
                        robot: bool = True) -> LeastDistances:
        """The least of :meth:`closest_distances`'s ``d`` over every link, and over
        ``links`` (names; those without collision geometry ignored), bit for bit; the
        compiled path skips the pairs that cannot be either least
        (:meth:`CompiledDistances.least
        <hri_tools.sim.truth_query.CompiledDistances.least>`). Arguments as
        :meth:`closest_distances`'s; ``robot`` False: the least over ``links`` only
        (``robot`` NaN)."""
        truth = self._method(method)
        poses = None if method == "pybullet" else self.model.link_pose_array(self._q)
        return truth.least_distances(links, max_distance, link_poses=poses,
                                     body_poses=obstacle_poses, robot=robot)

    def _method(self, method: str) -> CompiledDistances:
        """The ground truth, after checking ``method``."""
        if method not in DISTANCE_METHODS:
            raise CommandError(f"distance method {method!r} is not one of "
                               f"{', '.join(DISTANCE_METHODS)}")
        return self._compiled()

    def _compiled(self) -> CompiledDistances:
        """The compiled ground truth, built on first use."""
        if self._truth is None:
            robot = robot_primitives(self.urdf, self.collision_links, self.model.tree_links)
            self._truth = CompiledDistances(bullet=self._bullet, robot=robot, body=self.body,
                                            link_index=self.link_index,
                                            links=self.collision_links, sync=self.sync)
            self._truth.set_obstacles(self._obstacles)
        return self._truth

    def close(self) -> None:
        """Shut the physics server down."""
        self._bullet.close()
