"""Obstacle bodies the ground-truth tests place by hand around the stand-in, each a red
pybullet body registered with the plant."""

from __future__ import annotations

import numpy as np

from hri_tools.sim.obstacles import make_body
from hri_tools.sim.plant import Plant

RED = [1, 0, 0, 1]


def sphere(plant: Plant, radius: float, at: tuple[float, float, float]) -> int:
    """A sphere of ``radius`` (m) centred ``at`` (m, base frame); its body id."""
    return make_body(plant.bullet, "sphere", {"radius": radius}, RED, np.array(at))


def box(plant: Plant, half: float, at: tuple[float, float, float]) -> int:
    """A cube of half side ``half`` (m) centred ``at`` (m, base frame); its body id."""
    return make_body(plant.bullet, "box", {"halfExtents": [half] * 3}, RED, np.array(at))


def ball_in_pedestal(plant: Plant) -> int:
    """A 0.05 m sphere 0.02 m into the pedestal (a 0.26 × 0.26 × 0.9 m box at the
    origin): an exact −0.02 m, nearest point (0.13, 0, 0.5)."""
    return sphere(plant, 0.05, (0.16, 0.0, 0.5))


def block_in_pedestal(plant: Plant) -> int:
    """A 0.05 m cube whose centre is inside the pedestal: the cores overlap (pybullet's
    penetration depth)."""
    return box(plant, 0.05, (0.1, 0.0, 0.3))
