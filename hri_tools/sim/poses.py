"""Configurations for scenarios, found by numerical IK (``robot.solve_ik``) with
every joint well inside its limits.

The scenario files store the results (so that recordings never depend on an IK
run); :func:`start_configuration` and :func:`aim_configuration` are how those
numbers were produced, and the tests check that the stored ones still satisfy
what they were solved for. The stand-in's tool points along −z of
``*_link_tool0`` (the tool tip and the calibration target sit at z = −0.12 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.transforms import axis_angle_to_matrix
from hri_tools.robot import Chain, limit_margin, solve_ik
from hri_tools.sim.errors import SimError

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PoseSolution:
    """An IK solution: chain joint values, the smallest limit margin (fraction of
    the half-range, 1 = mid-range), and the tip's manipulability w(θ) (3.39)."""

    q: Array
    margin: float
    manipulability: float


def tool_rotation(direction: ArrayLike, roll: float) -> Array:
    """A tool0 orientation whose tool (−z axis) points along ``direction``,
    rotated by ``roll`` about it."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    z = -d
    ref = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.column_stack([x, y, z])
    return axis_angle_to_matrix(z, roll) @ R


def _candidates(chain: Chain, target: Array, direction: Array, link: str,
                seeds: list[Array], rolls: int) -> list[PoseSolution]:
    out = []
    for roll in np.linspace(-np.pi, np.pi, rolls, endpoint=False):
        R = tool_rotation(direction, float(roll))
        for q_seed in seeds:
            res = solve_ik(chain, target, q_seed, R_target=R, link=link, centering=1.0,
                           max_iter=2000)
            if res.converged:
                out.append(PoseSolution(res.q, float(limit_margin(res.q, chain.lower,
                                                                   chain.upper).min()),
                                        chain.manipulability(res.q)))
    return out


def start_configuration(chain: Chain, p0: ArrayLike, direction: ArrayLike = (1.0, 0.0, 0.0),
                        n_seeds: int = 8, rolls: int = 12, seed: int = 0) -> PoseSolution:
    """The tip at ``p0`` with the tool along ``direction``: the solution with the
    largest limit margin over ``rolls`` roll angles and ``n_seeds`` starts."""
    rng = np.random.default_rng(seed)
    seeds = [np.zeros(chain.n)] + [rng.uniform(0.6 * chain.lower, 0.6 * chain.upper)
                                   for _ in range(n_seeds - 1)]
    found = _candidates(chain, np.asarray(p0, float), np.asarray(direction, float), chain.tip,
                        seeds, rolls)
    if not found:
        raise SimError(f"no IK solution for {chain.name} at {list(p0)}")
    return max(found, key=lambda s: s.margin)


def _cone(direction: Array, cone: float) -> list[Array]:
    """``direction`` and four directions tilted by ``cone`` rad around it."""
    d = direction / np.linalg.norm(direction)
    if cone <= 0:
        return [d]
    a = np.cross(d, [0.0, 0.0, 1.0])
    a = a / np.linalg.norm(a) if np.linalg.norm(a) > 1e-9 else np.array([1.0, 0.0, 0.0])
    b = np.cross(d, a)
    return [d] + [axis_angle_to_matrix(ax, sign * cone) @ d for ax in (a, b)
                  for sign in (1.0, -1.0)]


def aim_configuration(chain: Chain, target: ArrayLike, look_from: ArrayLike, q_seed: ArrayLike,
                      link: str, rolls: int = 8, min_margin: float = 0.3,
                      cone: float = 0.35) -> PoseSolution:
    """``link`` at ``target`` with the tool pointing at ``look_from`` (e.g. the
    camera), or tilted from it by up to ``cone`` rad; among solutions with
    margin ≥ ``min_margin``, the one nearest ``q_seed``."""
    target = np.asarray(target, float)
    q_seed = np.asarray(q_seed, float)
    found: list[PoseSolution] = []
    for direction in _cone(np.asarray(look_from, float) - target, cone):
        found += [s for s in _candidates(chain, target, direction, link, [q_seed], rolls)
                  if s.margin >= min_margin]
        if found and direction is not None and len(found) >= 1 and cone == 0:
            break
    if not found:
        raise SimError(f"no IK solution for {link} at {target.tolist()} with margin "
                       f"≥ {min_margin}")
    return min(found, key=lambda s: float(np.linalg.norm(s.q - q_seed)))
