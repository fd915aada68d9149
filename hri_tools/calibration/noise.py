"""Per-observation noise of camera-frame target positions (weights of the robust solver).

Each position p_c is measured along its viewing ray: its covariance is
σ_r² d̂d̂ᵀ + σ_l² (I − d̂d̂ᵀ), with d̂ = p_c/‖p_c‖, a range σ_r from the depth
source and a lateral σ_l = ‖p_c‖ σ_px / f from the centroid's pixel noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.camera import PinholeCamera

Array = NDArray[np.float64]


@dataclass(frozen=True)
class NoiseModel:
    """1σ figures: centroid (px), apparent radius (px) for the area model, and the
    Kinect axial depth noise σ_z(z) = a + b (z − 0.4)² (m; sensor spec)."""

    centroid_px: float = 0.2
    radius_px: float = 0.25
    depth_a: float = 0.0012
    depth_b: float = 0.0019

    def axial_sigma(self, z: ArrayLike) -> Array:
        """σ_z(z) = a + b (z − 0.4)² (m)."""
        z = np.asarray(z, dtype=float)
        return self.depth_a + self.depth_b * (z - 0.4) ** 2


def ray_covariance(p_c: ArrayLike, range_sigma: ArrayLike, lateral_sigma: ArrayLike) -> Array:
    """(N, 3, 3) covariances σ_r² d̂d̂ᵀ + σ_l² (I − d̂d̂ᵀ)."""
    P = np.atleast_2d(np.asarray(p_c, dtype=float))
    d = P / np.linalg.norm(P, axis=1, keepdims=True)
    sr = np.broadcast_to(np.asarray(range_sigma, dtype=float), (len(P),))
    sl = np.broadcast_to(np.asarray(lateral_sigma, dtype=float), (len(P),))
    dd = d[:, :, None] * d[:, None, :]
    return sr[:, None, None] ** 2 * dd + sl[:, None, None] ** 2 * (np.eye(3) - dd)


def lateral_sigma(camera: PinholeCamera, p_c: ArrayLike, model: NoiseModel) -> Array:
    """σ_l = ‖p_c‖ σ_px / f (m), f the mean focal length."""
    P = np.atleast_2d(np.asarray(p_c, dtype=float))
    return np.linalg.norm(P, axis=1) * model.centroid_px / (0.5 * (camera.fx + camera.fy))


def area_covariance(camera: PinholeCamera, p_c: ArrayLike, area: ArrayLike,
                    model: NoiseModel) -> Array:
    """Covariance of area-model positions: a ∝ D⁻² so σ_D/D = σ_a/(2a) = σ_ρ/ρ,
    ρ = (a/π)^½ the apparent radius (px)."""
    P = np.atleast_2d(np.asarray(p_c, dtype=float))
    rho = np.sqrt(np.asarray(area, dtype=float) / np.pi)
    sr = np.linalg.norm(P, axis=1) * model.radius_px / rho
    return ray_covariance(P, sr, lateral_sigma(camera, P, model))


def depth_covariance(camera: PinholeCamera, p_c: ArrayLike, range_sigma: ArrayLike,
                     model: NoiseModel) -> Array:
    """Covariance of depth-image positions with the fitted range σ."""
    P = np.atleast_2d(np.asarray(p_c, dtype=float))
    return ray_covariance(P, range_sigma, lateral_sigma(camera, P, model))


def default_covariance(camera: PinholeCamera, p_c: ArrayLike, model: NoiseModel) -> Array:
    """Covariance of positions of unknown origin: range σ = σ_z(z) of the Kinect."""
    P = np.atleast_2d(np.asarray(p_c, dtype=float))
    return ray_covariance(P, model.axial_sigma(P[:, 2]), lateral_sigma(camera, P, model))
