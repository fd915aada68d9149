"""The Kinect v1 depth noise model (sensor spec): axial noise, disparity steps, range.

Facts carried from the sensor spec: axial noise σ_z(z) = 0.0012 + 0.0019 (z − 0.4)² m
(Nguyen, Izadi & Lovell 2012), depth resolution ≈ 2.85·10⁻³ z² m (Khoshelham &
Oude Elberink 2012), lateral noise ≈ 0.8 px, working range 0.4-4.0 m with 0 outside
(dissertation §4.2). Depths are metres; 0 means no reading.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.sensing.errors import SensingError

Array = NDArray[np.float64]

NOISE_A = 0.0012
NOISE_B = 0.0019
DISPARITY_STEP = 2.85e-3
LATERAL_PX = 0.8
MIN_RANGE = 0.4
MAX_RANGE = 4.0


def axial_sigma(z: ArrayLike, a: float = NOISE_A, b: float = NOISE_B) -> Array:
    """Axial standard deviation σ_z(z) = a + b (z − 0.4)² (m), z in metres."""
    z = np.asarray(z, dtype=float)
    return a + b * (z - 0.4) ** 2


def quantize_depth(z: ArrayLike, k: float = DISPARITY_STEP) -> Array:
    """Depth rounded to the disparity grid: 1/z on steps of ``k``, so Δz ≈ k z² (m).

    Zero (no reading) and non-finite values give 0; ``k = 0`` leaves depths as they are.
    """
    z = np.asarray(z, dtype=float)
    out = np.zeros_like(z)
    ok = np.isfinite(z) & (z > 0)
    if k <= 0:
        out[ok] = z[ok]
        return out
    steps = np.rint((1.0 / z[ok]) / k)
    steps = np.maximum(steps, 1.0)
    out[ok] = 1.0 / (steps * k)
    return out


def gate_range(z: ArrayLike, min_range: float = MIN_RANGE, max_range: float = MAX_RANGE) -> Array:
    """Depths outside [min_range, max_range] (and non-finite ones) set to 0, as the Kinect does."""
    z = np.asarray(z, dtype=float)
    ok = np.isfinite(z) & (z >= min_range) & (z <= max_range)
    return np.where(ok, z, 0.0)


def lateral_jitter(depth_m: ArrayLike, rng: np.random.Generator, sigma_px: float) -> Array:
    """Each pixel takes the depth of a neighbour offset by N(0, σ²) px per axis (rounded)."""
    depth = np.asarray(depth_m, dtype=float)
    if sigma_px <= 0:
        return depth.copy()
    h, w = depth.shape
    dv = np.rint(rng.normal(0.0, sigma_px, size=(h, w))).astype(np.intp)
    du = np.rint(rng.normal(0.0, sigma_px, size=(h, w))).astype(np.intp)
    rows = np.clip(np.arange(h)[:, None] + dv, 0, h - 1)
    cols = np.clip(np.arange(w)[None, :] + du, 0, w - 1)
    return depth[rows, cols]


def apply_noise(depth_m: ArrayLike, rng: np.random.Generator, a: float = NOISE_A,
                b: float = NOISE_B, k: float = DISPARITY_STEP, min_range: float = MIN_RANGE,
                max_range: float = MAX_RANGE, lateral_px: float = 0.0) -> Array:
    """A Kinect-like reading of a true depth image (m): lateral jitter (optional), axial
    Gaussian noise σ_z(z), disparity quantisation, then range gating (0 outside).

    Pixels with no true reading (0 or non-finite) stay 0. Deterministic for a given
    ``rng`` state.
    """
    depth = np.asarray(depth_m, dtype=float)
    if depth.ndim != 2:
        raise SensingError(f"depth image must be 2-D, got shape {depth.shape}")
    depth = np.where(np.isfinite(depth), depth, 0.0)
    depth = lateral_jitter(depth, rng, lateral_px)
    has = depth > 0
    noisy = depth + rng.standard_normal(depth.shape) * axial_sigma(depth, a, b)
    noisy = np.where(has, noisy, 0.0)
    return gate_range(quantize_depth(noisy, k), min_range, max_range)


def to_millimetres(depth_m: ArrayLike) -> NDArray[np.uint16]:
    """Metres to 16UC1 millimetres (rounded; 0 stays 0; clipped to 65535)."""
    z = np.asarray(depth_m, dtype=float)
    z = np.where(np.isfinite(z) & (z > 0), z, 0.0)
    return np.clip(np.rint(z * 1000.0), 0, 65535).astype(np.uint16)
