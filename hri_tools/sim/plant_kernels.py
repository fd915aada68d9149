"""The plant's compiled inner loops: the limits on a command and one period of the
joint state (:mod:`plant` documents the model)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

Array = NDArray[np.float64]


@njit(cache=True)
def _limit(u: np.ndarray, q: np.ndarray, qdot: np.ndarray, lower: np.ndarray,
           upper: np.ndarray, vmax: np.ndarray, dt: float, alpha: float, out: np.ndarray,
           cut: np.ndarray) -> float:
    """:func:`limit_command` into ``out`` (command) and ``cut`` (mask); returns s."""
    n = u.shape[0]
    scale = 1.0
    for i in range(n):
        mag = abs(u[i])
        if mag > vmax[i]:
            scale = min(scale, vmax[i] / mag)
    for i in range(n):
        v = u[i] * scale
        hi = ((upper[i] - q[i]) / dt - (1.0 - alpha) * qdot[i]) / alpha
        lo = ((lower[i] - q[i]) / dt - (1.0 - alpha) * qdot[i]) / alpha
        if hi < -vmax[i]:
            hi = -vmax[i]
        if lo > vmax[i]:
            lo = vmax[i]
        cut[i] = v > hi or v < lo
        if v < lo:
            v = lo
        if v > hi:
            v = hi
        out[i] = v
    return scale


def limit_command(u: Array, q: Array, qdot: Array, lower: Array, upper: Array,
                  vmax: Array, dt: float, alpha: float) -> tuple[Array, float, Array]:
    """Velocity and position limits on a joint velocity command.

    The whole ``u`` is scaled by ``s = min(1, min_i vmax_i/|u_i|)``; then each
    joint's command is bounded so that its next position, with the velocity
    response ``θ̇' = (1 − α) θ̇ + α u``, stays inside ``[lower, upper]``. Returns
    the command, ``s`` and a mask of the joints whose command was cut.
    """
    f = [np.ascontiguousarray(a, dtype=float) for a in (u, q, qdot, lower, upper, vmax)]
    out = np.empty(f[0].shape[0])
    cut = np.empty(f[0].shape[0], dtype=np.bool_)
    scale = _limit(*f, float(dt), float(alpha), out, cut)
    return out, scale, cut


@njit(cache=True)
def _advance(q: np.ndarray, qd: np.ndarray, u: np.ndarray, lower: np.ndarray,
             upper: np.ndarray, vmax: np.ndarray, dt: float, alpha: float, kinematic: bool,
             hit: np.ndarray) -> None:
    """One period in place on (q, qd) for command ``u`` (already limited).

    Kinematic: θ' = θ + u dt, θ̇' = u, eq. (3.1). Inner loop: θ̇' = (1 − α) θ̇ + α u,
    θ' = θ + θ̇' dt. Then a joint past a limit is put on it with θ̇' = 0 (``hit``),
    and (inner loop) a velocity over its limit is clipped to it.
    """
    for i in range(q.shape[0]):
        v = u[i] if kinematic else (1.0 - alpha) * qd[i] + alpha * u[i]
        x = q[i] + v * dt
        h = x < lower[i] or x > upper[i]
        if h:
            v = 0.0
        elif not kinematic:
            v = min(max(v, -vmax[i]), vmax[i])
        q[i] = min(max(x, lower[i]), upper[i])
        qd[i] = v
        hit[i] = h


@njit(cache=True)
def _step_chain(u_chain: np.ndarray, idx: np.ndarray, q: np.ndarray, qd: np.ndarray,
                lower: np.ndarray, upper: np.ndarray, vmax: np.ndarray, dt: float,
                alpha: float, kinematic: bool, u_cmd: np.ndarray, cut: np.ndarray,
                hit: np.ndarray) -> tuple[float, bool, bool]:
    """A chain's command (other joints 0) through :func:`_limit` and :func:`_advance`,
    in place on (q, qd); returns (s, whether every command is finite, whether a joint
    was cut or stopped)."""
    full = np.zeros(q.shape[0])
    finite = True
    for i in range(idx.shape[0]):
        full[idx[i]] = u_chain[i]
        finite = finite and np.isfinite(u_chain[i])
    if not finite:
        return 1.0, False, False
    scale = _limit(full, q, qd, lower, upper, vmax, dt, alpha, u_cmd, cut)
    _advance(q, qd, u_cmd, lower, upper, vmax, dt, alpha, kinematic, hit)
    either = False
    for i in range(q.shape[0]):
        either = either or cut[i] or hit[i]
    return scale, True, either
