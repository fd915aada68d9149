"""The plant's step as compiled loops take it (:mod:`hri_tools.replay.cycles`): what one
step did (:class:`StepInfo`), the closed-form step of one chain's command
(:data:`step_chain`) and the plant's constants it needs (:class:`ClosedFormStep`);
:mod:`plant` documents the model."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from hri_tools.sim.plant_kernels import _step_chain

Array = NDArray[np.float64]


class StepInfo(NamedTuple):
    """What one plant step did: the command actually applied (after the limits),
    whether it was scaled to the velocity limits, and which joints were stopped at
    a position limit (a named tuple: made every period)."""

    u: Array
    scale: float
    stopped: tuple[str, ...]


step_chain = _step_chain
"""The closed-form step of one chain's command, compiled (for compiled loops, with
a :class:`ClosedFormStep`): ``step_chain(u_chain, idx, q, qd, lower, upper, vmax,
dt, alpha, kinematic, u_cmd, cut, hit)``, in place on (q, qd)."""


class ClosedFormStep(NamedTuple):
    """The plant's closed-form step for compiled loops (the arguments of
    :data:`step_chain` but the command and the state): limits (n, every movable joint), dt, α and
    whether the plant is kinematic."""

    lower: Array
    upper: Array
    vmax: Array
    dt: float
    alpha: float
    kinematic: bool
