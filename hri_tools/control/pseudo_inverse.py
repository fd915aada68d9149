"""Weighted pseudo-inverse of the Jacobian (3.7), its damped variant, and the
null-space term of (3.28).

The weight W is diagonal, so it is passed as the vector ``w_inv`` of W⁻¹'s
diagonal. Compiled with numba: these run every cycle.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def weighted_pseudo_inverse(J: np.ndarray, w_inv: np.ndarray, damping: float = 0.0) -> np.ndarray:
    """Weighted pseudo-inverse J_w† = W⁻¹ Jᵀ (J W⁻¹ Jᵀ)⁻¹, eq. (3.7).

    ``J`` is m×n, ``w_inv`` the n diagonal entries of W⁻¹. With ``damping``
    λ > 0 the damped least-squares form W⁻¹ Jᵀ (J W⁻¹ Jᵀ + λ² I)⁻¹ (Nakamura &
    Hanafusa 1986) is returned instead; then J J_w† ≠ I near singularities.
    """
    m, n = J.shape
    A = np.empty((m, n))  # J W⁻¹
    for r in range(m):
        for c in range(n):
            A[r, c] = J[r, c] * w_inv[c]
    M = A @ J.T
    if damping > 0.0:
        for r in range(m):
            M[r, r] += damping * damping
    # M is symmetric, so (M⁻¹ A)ᵀ = Aᵀ M⁻¹ = W⁻¹ Jᵀ M⁻¹.
    return np.linalg.solve(M, A).T.copy()


@njit(cache=True)
def null_space_term(J: np.ndarray, J_pinv: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Homogeneous solution (I − J_w† J) y of (3.28), without forming the n×n projector."""
    return y - J_pinv @ (J @ y)
