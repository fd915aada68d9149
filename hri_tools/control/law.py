"""The control law (3.28) and the switches that turn each of its terms off."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hri_tools.control.pseudo_inverse import null_space_term, weighted_pseudo_inverse

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Terms:
    """Which terms of the controller act (all on by default).

    ``joint_limits``: W(θ) (3.8)-(3.11), else W = I; ``link_repulsion``: σ of
    the null-space term, else σ = 0; ``ee_repulsion``: f_r in (3.51);
    ``direction_change``: Algorithm I on f_r; ``task_switch``: tracking →
    regulation while an obstacle is within ρ of the EE (§3.4);
    ``velocity_limits``: scale u to the joint velocity limits;
    ``position_guard``: scale u so that no joint crosses a position limit.
    """

    joint_limits: bool = True
    link_repulsion: bool = True
    ee_repulsion: bool = True
    direction_change: bool = True
    task_switch: bool = True
    velocity_limits: bool = True
    position_guard: bool = True

    @classmethod
    def no_avoidance(cls) -> Terms:
        """Neither repulsive field, no direction change, no task switch."""
        return cls(link_repulsion=False, ee_repulsion=False, direction_change=False,
                   task_switch=False)


@njit(cache=True)
def _law(J: np.ndarray, v: np.ndarray, w_inv: np.ndarray, sigma: np.ndarray, use_sigma: bool,
         damping: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    J_pinv = weighted_pseudo_inverse(J, w_inv, damping)
    u_task = J_pinv @ v
    u_null = null_space_term(J, J_pinv, w_inv * sigma) if use_sigma else np.zeros(J.shape[1])
    return u_task + u_null, u_task, u_null


def control_law(J: Array, v: Array, w_inv: Array, sigma: Array | None,
                damping: float = 0.0) -> tuple[Array, Array, Array]:
    """u = J_w† v + (I − J_w† J) W⁻¹ σ, eq. (3.28), with J_w† from (3.7).

    ``J`` is the m×n task Jacobian, ``v`` the m-vector [v_p; v_o] (or v_p),
    ``w_inv`` W⁻¹'s diagonal, ``sigma`` the n-vector σ (None = 0). Returns
    (u, u_task = J_w† v, u_null = the homogeneous term).
    """
    J = np.ascontiguousarray(J, dtype=float)
    if sigma is None:
        return _law(J, v, w_inv, w_inv, False, float(damping))
    return _law(J, v, w_inv, np.ascontiguousarray(sigma, dtype=float), True, float(damping))
