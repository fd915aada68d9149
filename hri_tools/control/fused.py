"""The compiled control cycle: two numba kernels that run every numeric step of
:meth:`hri_tools.control.Controller.step` and write the cycle's record row in
place (:mod:`hri_tools.control.record`).

They hold no equation of their own: each step calls the per-equation function
that implements it (FK (2.9) and the Jacobian (2.27) of
:mod:`hri_tools.robot.kernels`; (B.5)-(B.6) and (3.17) of
:mod:`~hri_tools.control.quaternion_kernels`; (3.44)-(3.46) and σ of
:mod:`~hri_tools.control.link_repulsion`; (3.47)-(3.50) of
:mod:`~hri_tools.control.ee_repulsion`; Algorithm I of
:mod:`~hri_tools.control.direction_change`; (3.14), (3.18), (3.51) of
:mod:`~hri_tools.control.tasks.position`; (3.8)-(3.11) of
:mod:`~hri_tools.control.joint_limit_weight`; (3.7), (3.28) of
:mod:`~hri_tools.control.law`; (3.39) and the scalings of
:mod:`~hri_tools.control.safety`). Fusing them removes the Python glue between
those calls and the boxing of every intermediate array (each ndarray a numba
function returns to Python costs a ``_numba_unpickle`` call for its type);
only scalars cross back.

:func:`sense` runs steps 1-2 of a cycle (kinematics, distances, both fields);
the task's setpoint and the §3.4 switch are Python objects, decided between
the two kernels; :func:`act` runs steps 4-7 (task velocities, Algorithm I,
manipulability, W, the law, the scalings).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hri_tools.control.direction_change import _algorithm_i, frame_rate
from hri_tools.control.ee_repulsion import _ee_kernel
from hri_tools.control.joint_limit_weight import _switched_weight, near_limit
from hri_tools.control.law import _law
from hri_tools.control.link_repulsion import _link_field, _segment_ends, _sigma
from hri_tools.control.quaternion_kernels import quat_from_rotation, quat_orientation_error
from hri_tools.control.record import (
    F_BETA,
    F_D_EE,
    F_DT,
    F_E_O,
    F_E_P,
    F_ETA,
    F_F_R,
    F_F_R_MOD,
    F_FDOT_R,
    F_GAMMA,
    F_MANIPULABILITY,
    F_P,
    F_P_D,
    F_PD_DOT,
    F_Q_D,
    F_QUAT,
    F_REGULATING,
    F_SCALE,
    F_SIGMA,
    F_STATUS,
    F_T,
    F_TAU,
    F_THETA,
    F_U,
    F_U_NULL,
    F_U_TASK,
    F_V_O,
    F_V_P,
    F_W_DIAG,
    F_WAYPOINT,
)
from hri_tools.control.safety import manipulability, position_scale, velocity_scale
from hri_tools.control.status import Status
from hri_tools.control.tasks.position import task_velocity
from hri_tools.robot.kernels import chain_frames, mul_rigid, point_jacobian

# bits of the ``terms`` mask (Terms, plus the link mode)
T_JOINT_LIMITS = 1
T_LINK_REPULSION = 2
T_EE_REPULSION = 4
T_DIRECTION_CHANGE = 8
T_POSITION_GUARD = 16
T_VELOCITY_LIMITS = 32
T_NEAREST = 64

# entries of the ``params`` vector
P_K_LO, P_V_MAX, P_RHO, P_B, P_FDOT_MAX, P_C, P_NEAR_MARGIN, P_MIN_W, P_DAMPING = range(9)
N_PARAMS = 9

# entries of CycleState.first
FIRST_F_R, FIRST_CLOUD, FIRST_W = 0, 1, 2


class CycleConstants(NamedTuple):
    """What a controller's compiled cycle reads and never changes (n joints, K link
    segments; all in the chain's base frame)."""

    fixed: NDArray[np.float64]  # (n, 4, 4) each joint's fixed transform from its parent
    axes: NDArray[np.float64]  # (n, 3) joint axes, unit, in the joint frames
    prismatic: NDArray[np.bool_]  # (n,) which joints are prismatic
    tip_anchor: int  # the joint frame the EE (tool0) hangs from
    tip_offset: NDArray[np.float64]  # (4, 4) EE pose in that joint frame (m)
    seg_anchors: NDArray[np.int64]  # (K, 2) joint frames of each segment's two ends
    seg_offsets: NDArray[np.float64]  # (K, 2, 3) the ends in those frames (m)
    eta_lim: NDArray[np.float64]  # (K,) η_lim per segment (m)
    seg_active: NDArray[np.int64]  # (K,) joints that move each segment
    off: NDArray[np.int64]  # the record row's field offsets (RecordLayout.offsets)
    terms: int  # the T_* mask
    params: NDArray[np.float64]  # (N_PARAMS,) the P_* entries (SI units)
    m: int  # task dimension, 3 or 6
    K_p: NDArray[np.float64]  # (3, 3) position gain (1/s)
    K_o: NDArray[np.float64]  # (3, 3) orientation gain (rad/s)
    limits: NDArray[np.float64]  # (3, n) lower, upper (rad or m), velocity limit (/s)


class CycleState(NamedTuple):
    """What a compiled cycle updates in place: scratch the two kernels share, the
    state of ḟ_r (:func:`~hri_tools.control.direction_change.frame_rate`) and of the
    switch of (3.11)."""

    J6: NDArray[np.float64]  # (6, n) tip Jacobian of this cycle (scratch)
    f_r_raw: NDArray[np.float64]  # (3,) f_r (3.50) of this cycle (m/s, scratch)
    f_prev: NDArray[np.float64]  # (3,) the previous cycle's f_r (m/s)
    rates: NDArray[np.float64]  # (2, 3) ḟ_EE and ḟ_obs (m/s²)
    stamp: NDArray[np.float64]  # (1,) the previous cycle's cloud stamp (s)
    w_prev: NDArray[np.float64]  # (n,) previous |∂H/∂θ| (3.11)
    first: NDArray[np.bool_]  # (3,) no previous f_r, cloud, |∂H/∂θ| yet (FIRST_*)

# ``sense`` outcomes
SENSE_OK = 0
SENSE_BAD_THETA = 1
SENSE_BAD_POINTS = 2

# ``act`` outcomes
ACT_OK = 0
ACT_SINGULAR = 1
ACT_INVALID = 2

_EE_OBSTACLE = int(Status.EE_OBSTACLE)
_LINK_OBSTACLE = int(Status.LINK_OBSTACLE)
_DIRECTION_CHANGED = int(Status.DIRECTION_CHANGED)
_NEAR_JOINT_LIMIT = int(Status.NEAR_JOINT_LIMIT)
_SINGULAR_STOP = int(Status.SINGULAR_STOP)
_INVALID_VALUE = int(Status.INVALID_VALUE)
_JOINT_BOUND = int(Status.JOINT_BOUND)
_VELOCITY_SCALED = int(Status.VELOCITY_SCALED)


@njit(cache=True)
def sense(th: np.ndarray, P: np.ndarray, row: np.ndarray, c: CycleConstants,
          s: CycleState) -> tuple[int, int, float]:
    """Steps 1-2 of a cycle into ``row``: θ (n, rad) in, p, q (tool0), d_EE, η per
    segment and σ (0 unless the link repulsion is on); the 6×n tip Jacobian into
    ``s.J6``, the EE field's f_r (3.50) into ``s.f_r_raw``. ``P``: obstacle points
    (N, 3, base frame, m).

    Returns (outcome, status flags, number of non-finite points)."""
    off, J6, f_r_raw, params, terms = c.off, s.J6, s.f_r_raw, c.params, c.terms
    fixed, axes, prismatic, tip_anchor = c.fixed, c.axes, c.prismatic, c.tip_anchor
    eta_lim = c.eta_lim
    n = th.shape[0]
    for i in range(n):
        row[off[F_THETA] + i] = th[i]
    for i in range(n):
        if not math.isfinite(th[i]):
            return SENSE_BAD_THETA, 0, 0
    frames = chain_frames(fixed, axes, prismatic, th)
    T = np.empty((4, 4))
    mul_rigid(frames[tip_anchor], c.tip_offset, T)
    p = row[off[F_P]:off[F_P] + 3]
    p[0] = T[0, 3]
    p[1] = T[1, 3]
    p[2] = T[2, 3]
    quat_from_rotation(T, row[off[F_QUAT]:off[F_QUAT] + 4])
    J6[:, :] = point_jacobian(frames, axes, prismatic, tip_anchor + 1, p)

    N = P.shape[0]
    pts = np.empty((3, N))
    for j in range(N):
        pts[0, j] = P[j, 0]
        pts[1, j] = P[j, 1]
        pts[2, j] = P[j, 2]
    f_r, _, d_min, _, _, n_bad = _ee_kernel(p, pts, params[P_V_MAX], params[P_RHO], params[P_B])
    if n_bad:
        return SENSE_BAD_POINTS, 0, n_bad
    status = 0
    row[off[F_D_EE]] = d_min
    f_r_raw[:] = f_r
    if d_min < params[P_RHO]:
        status |= _EE_OBSTACLE

    ends = _segment_ends(frames, c.seg_anchors, c.seg_offsets)
    wrench, eta, _, _ = _link_field(ends, pts, eta_lim, params[P_K_LO],
                                    (terms & T_NEAREST) != 0)
    K = eta.shape[0]
    row[off[F_ETA]:off[F_ETA] + K] = eta
    active = False
    for k in range(K):
        if eta[k] <= eta_lim[k]:
            active = True
    sigma = row[off[F_SIGMA]:off[F_SIGMA] + n]
    sigma[:] = 0.0
    if active:
        status |= _LINK_OBSTACLE
        if terms & T_LINK_REPULSION:
            J0 = point_jacobian(frames, axes, prismatic, tip_anchor + 1, np.zeros(3))
            sigma[:] = _sigma(J0, wrench, c.seg_active)
    return SENSE_OK, status, 0


@njit(cache=True)
def act(row: np.ndarray, c: CycleConstants, s: CycleState, p_d: np.ndarray,
        pd_dot: np.ndarray, q_d: np.ndarray, w_d: np.ndarray, t: float, dt: float,
        cloud_t: float, tau: float, regulating: bool, waypoint: int,
        status: int) -> tuple[int, int, float]:
    """Steps 4-7 of a cycle into ``row``, after :func:`sense` and the setpoint
    (p_d (3, m), ṗ_d (3, m/s), q_d (4, unit), ω_d (3, rad/s), all base frame; t, dt,
    the cloud's stamp, τ in s): e_p (3.12), ḟ_r
    (:func:`~hri_tools.control.direction_change.frame_rate`) and Algorithm I, v_p (3.51),
    e_o (3.17) and v_o (3.18) for m = 6, w (3.39), W (3.11), u (3.28) and the
    scalings of the whole u; the state ``s`` updated.

    Returns (outcome, status flags, w)."""
    off, J6, f_r_raw, params, terms, m = c.off, s.J6, s.f_r_raw, c.params, c.terms, c.m
    K_p, K_o, limits, w_prev, first = c.K_p, c.K_o, c.limits, s.w_prev, s.first
    n = J6.shape[1]
    p = row[off[F_P]:off[F_P] + 3]
    quat = row[off[F_QUAT]:off[F_QUAT] + 4]
    row[off[F_T]] = t
    row[off[F_DT]] = dt
    row[off[F_TAU]] = tau
    row[off[F_REGULATING]] = 1.0 if regulating else 0.0
    row[off[F_WAYPOINT]] = waypoint
    row[off[F_P_D]:off[F_P_D] + 3] = p_d
    row[off[F_PD_DOT]:off[F_PD_DOT] + 3] = pd_dot
    row[off[F_Q_D]:off[F_Q_D] + 4] = q_d
    e_p = row[off[F_E_P]:off[F_E_P] + 3]
    for r in range(3):
        e_p[r] = p_d[r] - p[r]  # (3.12)

    # f_r, its rate (the obstacle's between frames) and Algorithm I
    f_r = row[off[F_F_R]:off[F_F_R] + 3]
    fdot_r = row[off[F_FDOT_R]:off[F_FDOT_R] + 3]
    use_ee = (terms & T_EE_REPULSION) != 0
    for r in range(3):
        f_r[r] = f_r_raw[r] if use_ee else 0.0
    frame_rate(f_r, dt, cloud_t, s.f_prev, s.rates, s.stamp, s.first[:2], fdot_r)
    f_r_mod = row[off[F_F_R_MOD]:off[F_F_R_MOD] + 3]
    f_r_mod[:] = f_r
    row[off[F_BETA]] = math.nan
    row[off[F_GAMMA]] = math.nan
    if use_ee and (terms & T_DIRECTION_CHANGE):
        fm, beta, gamma, modified = _algorithm_i(f_r, fdot_r, params[P_FDOT_MAX], params[P_C])
        f_r_mod[:] = fm
        row[off[F_BETA]] = beta
        row[off[F_GAMMA]] = gamma
        if modified:
            status |= _DIRECTION_CHANGED

    v = np.empty(m)
    v_p = row[off[F_V_P]:off[F_V_P] + 3]
    task_velocity(e_p, K_p, pd_dot, f_r_mod, v_p)  # (3.51)
    e_o = row[off[F_E_O]:off[F_E_O] + 3]
    v_o = row[off[F_V_O]:off[F_V_O] + 3]
    v[:3] = v_p
    if m == 6:
        quat_orientation_error(q_d, quat, e_o)  # (3.17)
        task_velocity(e_o, K_o, w_d, np.zeros(3), v_o)  # (3.18)
        v[3:] = v_o
    else:
        e_o[:] = 0.0
        v_o[:] = 0.0

    th = row[off[F_THETA]:off[F_THETA] + n]
    lower, upper, v_limit = limits[0], limits[1], limits[2]
    if near_limit(th, lower, upper, params[P_NEAR_MARGIN]):
        status |= _NEAR_JOINT_LIMIT

    J = np.empty((m, n))
    J[:, :] = J6[:m]
    w = manipulability(J)  # (3.39)
    row[off[F_MANIPULABILITY]] = w
    w_diag = row[off[F_W_DIAG]:off[F_W_DIAG] + n]
    if terms & T_JOINT_LIMITS:
        w_diag[:] = _switched_weight(th, lower, upper, w_prev, first[FIRST_W])  # (3.11)
        first[FIRST_W] = False
    else:
        w_diag[:] = 1.0
    u_task = row[off[F_U_TASK]:off[F_U_TASK] + n]
    u_null = row[off[F_U_NULL]:off[F_U_NULL] + n]
    u = row[off[F_U]:off[F_U] + n]
    if w < params[P_MIN_W]:
        u_task[:] = 0.0
        u_null[:] = 0.0
        u[:] = 0.0
        row[off[F_SCALE]] = 0.0
        status |= _SINGULAR_STOP
        row[off[F_STATUS]] = status
        return ACT_SINGULAR, status, w

    sigma = row[off[F_SIGMA]:off[F_SIGMA] + n]
    w_inv = 1.0 / w_diag  # W_ii ≥ 1, or inf (frozen joint) → 0
    uu, ut, un = _law(J, v, w_inv, sigma, (terms & T_LINK_REPULSION) != 0,
                      params[P_DAMPING])  # (3.28)
    u_task[:] = ut
    u_null[:] = un
    total = 0.0
    for i in range(n):
        total += uu[i]
    if not math.isfinite(total):
        u[:] = 0.0
        row[off[F_SCALE]] = 0.0
        status |= _INVALID_VALUE
        row[off[F_STATUS]] = status
        return ACT_INVALID, status, w

    scale = 1.0
    if terms & T_POSITION_GUARD:
        s = position_scale(th, uu, dt, lower, upper)
        if s < 1.0:
            status |= _JOINT_BOUND
            scale = s
    if terms & T_VELOCITY_LIMITS:
        s = velocity_scale(scale * uu, v_limit)
        if s < 1.0:
            status |= _VELOCITY_SCALED
            scale *= s
    if scale < 1.0:
        for i in range(n):
            u[i] = scale * uu[i]
    else:
        u[:] = uu
    row[off[F_SCALE]] = scale
    row[off[F_STATUS]] = status
    return ACT_OK, status, w
