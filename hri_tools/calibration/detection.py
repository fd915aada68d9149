"""Target detection in RGB frames (§4.1): centroid (x_v, y_v) and area a_v in pixels.

The target is a sphere in a saturated colour (red on the stand-in). A pixel is
a target pixel when its red channel is at least ``min_value`` and exceeds both
other channels by ``min_margin``; the largest 8-connected blob is the target.
Frames where it cannot be trusted are rejected with one of :data:`REASONS`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import ndimage

from hri_tools.calibration.errors import DetectionError

REASONS = ("not_found", "too_small", "partly_out_of_view", "occluded", "ambiguous")
"""Why a frame was rejected: no target pixel; blob under ``min_area``; blob touching
the image border; blob not disc-like (elongated or bitten); two comparable blobs."""


@dataclass(frozen=True)
class DetectorParams:
    """Thresholds of :func:`detect_target`."""

    min_value: int = 50
    min_margin: int = 40
    min_area: int = 12
    border: int = 1
    min_axis_ratio: float = 0.7
    min_fill: float = 0.7
    max_secondary: float = 0.25


@dataclass(frozen=True)
class Detection:
    """Centroid (u, v) = (x_v, y_v) and area a_v (px) of the target, with the blob's
    minor/major axis ratio and fill ratio; ``reason`` is set when rejected."""

    u: float
    v: float
    area: float
    axis_ratio: float = float("nan")
    fill: float = float("nan")
    reason: str | None = None

    @property
    def ok(self) -> bool:
        """True when the detection is usable."""
        return self.reason is None


def target_mask(rgb: ArrayLike, params: DetectorParams | None = None) -> np.ndarray:
    """Boolean mask of target-coloured pixels of an (H, W, 3) RGB image."""
    p = params or DetectorParams()
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] < 3:
        raise DetectionError(f"RGB image must be (H, W, 3), got shape {img.shape}")
    r = img[..., 0].astype(np.int32)
    gb = np.maximum(img[..., 1], img[..., 2]).astype(np.int32)
    return (r >= p.min_value) & (r - gb >= p.min_margin)


def _reject(reason: str, u: float = float("nan"), v: float = float("nan"),
            area: float = 0.0, ratio: float = float("nan"), fill: float = float("nan")
            ) -> Detection:
    return Detection(u, v, area, ratio, fill, reason)


def detect_target(rgb: ArrayLike, params: DetectorParams | None = None) -> Detection:
    """Detect the target: centroid = mean pixel centre of the blob, area = pixel count.

    Disc-likeness uses the blob's second moments (λ_min ≤ λ_max): axis ratio
    (λ_min/λ_max)^½ (a sphere's silhouette is an ellipse of ratio ≈ cosθ, ≥ 0.8
    in a Kinect's view) and fill = area / (π ρ_max²) with ρ_max the largest
    distance from the centroid to a pixel's far corner scaled by the axis ratio.
    """
    p = params or DetectorParams()
    mask = target_mask(rgb, p)
    if not mask.any():
        return _reject("not_found")
    labels, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    sizes = np.bincount(labels.ravel())[1:]
    order = np.argsort(sizes)[::-1]
    main = int(order[0]) + 1
    area = float(sizes[order[0]])
    vv, uu = np.nonzero(labels == main)
    u, v = float(uu.mean()), float(vv.mean())
    if area < p.min_area:
        return _reject("too_small", u, v, area)
    H, W = mask.shape
    b = p.border
    if uu.min() < b or vv.min() < b or uu.max() > W - 1 - b or vv.max() > H - 1 - b:
        return _reject("partly_out_of_view", u, v, area)
    if n > 1 and sizes[order[1]] > p.max_secondary * area:
        return _reject("ambiguous", u, v, area)
    du, dv = uu - u, vv - v
    cov = np.array([[du @ du, du @ dv], [du @ dv, dv @ dv]]) / area + np.eye(2) / 12.0
    lam = np.linalg.eigvalsh(cov)
    ratio = float(np.sqrt(lam[0] / lam[1]))
    # distance to the far corner of each pixel, in the ellipse's metric
    w, V = np.linalg.eigh(cov)
    coords = np.stack([du, dv], 1) @ V
    scaled = coords / np.sqrt(w / w[1])
    rho = float(np.max(np.linalg.norm(scaled, axis=1))) + 0.5
    fill = float(area / (np.pi * rho**2 * ratio))
    if ratio < p.min_axis_ratio or fill < p.min_fill:
        return _reject("occluded", u, v, area, ratio, fill)
    return Detection(u, v, area, ratio, fill)


def detect_all(images: Iterable[ArrayLike], params: DetectorParams | None = None
               ) -> list[Detection]:
    """:func:`detect_target` on every image."""
    return [detect_target(img, params) for img in images]


def rejection_counts(detections: Iterable[Detection]) -> dict[str, int]:
    """How many detections were rejected for each reason (only reasons that occurred)."""
    c = Counter(d.reason for d in detections if d.reason is not None)
    return {r: c[r] for r in REASONS if c[r]}
