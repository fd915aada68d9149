"""The setpoint of a :class:`~hri_tools.control.tasks.base.CompiledReference`, for
the compiled cycles of the replay (:mod:`hri_tools.replay.cycles`).

A regulation holds its point; a circle is :func:`~hri_tools.control.tasks.circle.circle_point`;
waypoints hold the current one (also while holding a reached one for its
``hold``, until the hold's end, which is an event). A waypoint switch is an event the Python
:meth:`~hri_tools.control.tasks.waypoints.Waypoints.setpoint` decides and records:
the kernel reports, instead of a setpoint, that the cycle must run in Python
whenever the end effector may be within the tolerance (with a relative margin of
1e-9, far wider than the rounding of ``np.linalg.norm``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hri_tools.control.tasks.base import REF_CIRCLE, REF_REGULATION
from hri_tools.control.tasks.circle import circle_point

WAYPOINT_MARGIN = 1e-9  # relative


@njit(cache=True)
def setpoint_kernel(kind: int, values: np.ndarray, points: np.ndarray, index: int,
                    done: bool, tau: float, t: float, p: np.ndarray, p_d: np.ndarray,
                    pd_dot: np.ndarray) -> bool:
    """p_d and ṗ_d at reference time ``tau`` (s), cycle time ``t`` (s), the end
    effector at ``p`` (m); False when the cycle must run in Python (a waypoint may
    be reached, or its hold ends: module doc)."""
    if kind == REF_CIRCLE:
        circle_point(values, tau, p_d, pd_dot)
        return True
    if kind != REF_REGULATION and values[1] > -math.inf:  # holding a reached waypoint
        if t >= values[1]:
            return False
    elif kind != REF_REGULATION and not done:
        e2 = 0.0
        for i in range(3):
            e = points[index, i] - p[i]
            e2 += e * e
        if math.sqrt(e2) < values[0] * (1.0 + WAYPOINT_MARGIN):
            return False
    for i in range(3):
        p_d[i] = points[index, i]
        pd_dot[i] = 0.0
    return True
