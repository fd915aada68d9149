"""Changing the direction of the repulsive vector: Algorithm I (Flacco et al. 2012)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

_PARALLEL = 1e-12  # ‖(s × r) × s‖ = sin β below this: s ∥ r


@njit(cache=True)
def orthogonal_unit(s: np.ndarray) -> np.ndarray:
    """A unit vector orthogonal to unit ``s`` (3,), chosen deterministically: the
    base axis least aligned with s (lowest index on ties) minus its component
    along s."""
    k = 0
    for i in range(1, 3):
        if abs(s[i]) < abs(s[k]):
            k = i
    t = -s[k] * s
    t[k] += 1.0
    return t / math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])


@njit(cache=True)
def turn_angle(beta: float, fdot_norm: float, fdot_max: float, c: float) -> float:
    """γ = β + (π/2 − β) / (1 + exp(−(2‖ḟ_r‖/ḟ_r,max − 1) c)), Algorithm I.

    [resolved] The printed (β − π/2) would turn the vector the wrong way; with
    (π/2 − β), γ goes from ≈ β at ḟ_r = 0 toward π/2 as ‖ḟ_r‖ → ḟ_r,max.
    """
    x = -(2.0 * fdot_norm / fdot_max - 1.0) * c
    sig = 0.0 if x > 700.0 else 1.0 / (1.0 + math.exp(x))
    return beta + (math.pi / 2.0 - beta) * sig


@njit(cache=True)
def frame_rate(f: np.ndarray, dt: float, cloud_t: float, f_prev: np.ndarray,
               rates: np.ndarray, stamp: np.ndarray, first: np.ndarray,
               out: np.ndarray) -> None:
    """ḟ_r = df_r/dt of Algorithm I with the obstacle cloud held between camera
    frames: into ``out`` (3, m/s²), ḟ_r = ḟ_EE + ḟ_obs, where

    - ḟ_EE, the change that the end effector's own motion makes on the held cloud,
      is the backward difference (f_r(t) − f_r(t − dt)) / dt of every cycle that
      sees the same cloud as the one before (held at a new frame);
    - ḟ_obs, the change that the obstacle's motion makes, is measured once per
      frame, at the first cycle that sees it: the step of f_r at that cycle less
      ḟ_EE dt, over the interval between the two frames' stamps; held until the
      next frame.

    ``f``: f_r (3.50) now (3, m/s, base frame); ``dt``: the cycle's period (s);
    ``cloud_t``: the stamp of the cloud this cycle sees (s; a new value is a new
    frame; a cloud that changes every cycle, stamped at the cycle's time, makes this
    the plain backward difference up to rounding, relative 1e-11: the step less
    ḟ_EE dt, over the interval, is not computed as the step over dt). State, updated:
    ``f_prev`` (3) the previous f_r, ``rates`` (2, 3) [ḟ_EE; ḟ_obs], ``stamp`` (1)
    the previous cloud's stamp, ``first`` = [no previous f_r, no previous cloud].
    The first cycle gives ḟ_r = 0; the first frame, and the first after NaN
    stamps (no cloud yet), ḟ_obs = 0. Stamps are checked by the caller
    (:meth:`Controller.check_cloud_t`: NaN only before the first frame, otherwise
    finite, ≤ the cycle's time, non-decreasing), so a new frame's interval is > 0
    here.

    Why: the cloud steps once per frame, so the plain difference is ≈ ḟ_EE between
    frames and (frame step)/dt at one cycle of each frame, kicks far above
    ḟ_r,max (docs/control.md).
    """
    new_frame = first[1] or cloud_t != stamp[0]
    if first[0]:
        for r in range(3):
            out[r] = 0.0
            rates[0, r] = 0.0
            rates[1, r] = 0.0
    else:
        interval = cloud_t - stamp[0]
        for r in range(3):
            d = (f[r] - f_prev[r]) / dt
            if not new_frame:
                rates[0, r] = d
            elif first[1] or not interval > 0.0:
                rates[1, r] = 0.0
            else:
                rates[1, r] = (d - rates[0, r]) * dt / interval
            out[r] = rates[0, r] + rates[1, r]
    for r in range(3):
        f_prev[r] = f[r]
    stamp[0] = cloud_t
    first[0] = False
    first[1] = False


@dataclass(frozen=True)
class DirectionChange:
    """Result of :func:`change_direction`: the vector to use, β and γ (rad; NaN
    when f_r or ḟ_r is zero) and whether it was modified."""

    f_r_mod: Array
    beta: float
    gamma: float
    modified: bool


@njit(cache=True)
def _algorithm_i(f_r: np.ndarray, fdot_r: np.ndarray, fdot_max: float,
                 c: float) -> tuple[np.ndarray, float, float, bool]:
    """Algorithm I on plain arrays; see :func:`change_direction`."""
    fr_norm = math.sqrt(f_r[0] * f_r[0] + f_r[1] * f_r[1] + f_r[2] * f_r[2])
    fd_norm = math.sqrt(fdot_r[0] * fdot_r[0] + fdot_r[1] * fdot_r[1] + fdot_r[2] * fdot_r[2])
    if fr_norm == 0.0 or fd_norm == 0.0:
        return f_r.copy(), math.nan, math.nan, False
    s = fdot_r / fd_norm
    r = f_r / fr_norm
    beta = math.acos(min(1.0, max(-1.0, s[0] * r[0] + s[1] * r[1] + s[2] * r[2])))
    if beta >= math.pi / 2.0:
        return f_r.copy(), beta, beta, False
    nvec = np.cross(s, r)  # n = s × r
    m = np.cross(nvec, s)  # n × s
    m_norm = math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])
    t = orthogonal_unit(s) if m_norm < _PARALLEL else m / m_norm
    gamma = turn_angle(beta, fd_norm, fdot_max, c)
    return fr_norm * (math.cos(gamma) * s + math.sin(gamma) * t), beta, gamma, True


def change_direction(f_r: ArrayLike, fdot_r: ArrayLike, fdot_max: float,
                     c: float) -> DirectionChange:
    """Algorithm I: turn f_r toward the normal of ḟ_r when the obstacle approaches.

    s = ḟ_r/‖ḟ_r‖, r = f_r/‖f_r‖, β = arccos(sᵀr). If β < π/2: n = s × r,
    t = (n × s)/‖n × s‖, γ from :func:`turn_angle`, f_r,mod = ‖f_r‖ (cos γ s +
    sin γ t); else f_r,mod = f_r. f_r is returned unchanged (the same values)
    when f_r = 0, ḟ_r = 0 or β ≥ π/2. When s ∥ r (n = 0), t is
    :func:`orthogonal_unit` (s).
    """
    f = np.ascontiguousarray(f_r, dtype=float).reshape(3)
    fd = np.ascontiguousarray(fdot_r, dtype=float).reshape(3)
    f_mod, beta, gamma, modified = _algorithm_i(f, fd, float(fdot_max), float(c))
    return DirectionChange(f_mod, beta, gamma, modified)
