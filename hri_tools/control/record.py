"""What one control cycle did: :class:`CycleRecord`, and stacking a run's records."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(slots=True)
class CycleRecord:
    """One cycle: inputs, errors, every term of the law, distances and the status.

    Treat it as read-only (it is not frozen only because frozen dataclasses are
    several times slower to build, and one is built every cycle).

    Vectors are in the base frame. ``e_o``/``v_o`` are zero for a position
    task; distances are inf without obstacle points; ``beta``/``gamma`` are NaN
    when Algorithm I did not run. ``eta`` is per link segment, measured to the
    segment axis (subtract the link radius for the surface clearance).
    """

    t: float
    dt: float
    tau: float
    status: int
    regulating: bool
    waypoint: int
    theta: Array
    p: Array
    quat: Array
    p_d: Array
    pd_dot: Array
    q_d: Array
    e_p: Array
    e_o: Array
    v_p: Array
    v_o: Array
    f_r: Array
    fdot_r: Array
    f_r_mod: Array
    beta: float
    gamma: float
    d_ee: float
    eta: Array
    sigma: Array
    w_diag: Array
    u_task: Array
    u_null: Array
    u: Array
    manipulability: float
    scale: float
    message: str

    @property
    def eta_min(self) -> float:
        """The smallest link-obstacle distance of the cycle (inf without points)."""
        return float(np.min(self.eta)) if self.eta.size else float("inf")


FIELDS: tuple[str, ...] = tuple(f.name for f in fields(CycleRecord))


def stack(records: Sequence[CycleRecord]) -> dict[str, np.ndarray]:
    """A run's records as arrays, one per field, first axis = cycle."""
    out: dict[str, np.ndarray] = {}
    for name in FIELDS:
        values = [getattr(r, name) for r in records]
        out[name] = np.array(values, dtype=object if name == "message" else None)
    return out
