"""The robot's bounding segments with padded radii and label codes, at one configuration.

Each segment J_i → J_i+1 (length ℓ, radius r_i) is the input of all three bounding-shape
methods (§4.3.1). The radius used is r_i + padding + padding_per_link[name]; a
per-link key may name a segment (``pedestal``, ``arm_left_link_2_l``) or the link it
rides on (``base_link``). A *fitted* segment (``robot.segments.X.fitted``, written by
``hri robot shapes``) is a cylinder whose ends lie on the link's geometry rather than on
joint axes: the methods then keep their shapes from running past those ends
(:func:`spheres.sphere_ends`, :func:`cylinders.build_cylinders`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hri_tools.config import Segment
from hri_tools.filtering.errors import FilterError
from hri_tools.robot import RobotModel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class LinkSegments:
    """Segments at one configuration: ``ends`` (K, 2, 3; m, the robot's root frame),
    padded ``radii`` (K; m), ``names``, the ``links`` they ride on, their label
    ``codes`` (index in ``RobotModel.links`` + 1), whether each is ``fitted`` to its
    link's geometry (K; default: none is) and the ``padding`` included in its radius
    (K; m; default 0). :class:`FilterError` if ``fitted`` or ``padding`` is not one
    value per segment."""

    names: tuple[str, ...]
    links: tuple[str, ...]
    codes: NDArray[np.uint16]
    ends: Array
    radii: Array
    fitted: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))
    padding: Array = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        for name, dtype in (("fitted", bool), ("padding", float)):
            if len(getattr(self, name)) == 0 and len(self.names) > 0:
                object.__setattr__(self, name, np.zeros(len(self.names), dtype=dtype))
            if len(getattr(self, name)) != len(self.names):
                raise FilterError(f"{len(getattr(self, name))} values of {name} for "
                                  f"{len(self.names)} segments")

    @property
    def lengths(self) -> Array:
        """ℓ = ‖p_Ji+1 − p_Ji‖ per segment."""
        out = np.empty(len(self.names))
        segment_lengths(np.ascontiguousarray(self.ends, dtype=float), out)
        return out

    def __len__(self) -> int:
        return len(self.names)


@njit(cache=True)
def segment_lengths(ends: Array, out: Array) -> None:
    """ℓ = ‖p_Ji+1 − p_Ji‖ of each segment (K, 2, 3) into ``out`` (K)."""
    for s in range(ends.shape[0]):
        dx = ends[s, 1, 0] - ends[s, 0, 0]
        dy = ends[s, 1, 1] - ends[s, 0, 1]
        dz = ends[s, 1, 2] - ends[s, 0, 2]
        out[s] = np.sqrt(dx * dx + dy * dy + dz * dz)


def resolve_padding(names: tuple[str, ...], links: tuple[str, ...], padding: float,
                    per_link: Mapping[str, float] | None) -> Array:
    """Padding per segment: the global value plus any per-segment or per-link value."""
    if padding < 0:
        raise FilterError(f"padding {padding!r} m must be ≥ 0")
    pad = np.full(len(names), float(padding))
    for key, extra in (per_link or {}).items():
        hit = [i for i, (n, ln) in enumerate(zip(names, links, strict=True))
               if key in (n, ln)]
        if not hit:
            raise FilterError(f"padding_per_link.{key}: no segment or link of that name "
                              f"(segments: {', '.join(names)})")
        if extra < 0:
            raise FilterError(f"padding_per_link.{key}: value {extra!r} m must be ≥ 0")
        pad[hit] += float(extra)
    return pad


def segment_codes(model: RobotModel, links: tuple[str, ...]) -> NDArray[np.uint16]:
    """Label code per segment: index of its link in ``model.links`` + 1."""
    index = {ln: i for i, ln in enumerate(model.links)}
    missing = [ln for ln in links if ln not in index]
    if missing:
        raise FilterError(f"segment link {missing[0]!r} is not a link of {model.name}")
    return np.array([index[ln] + 1 for ln in links], dtype=np.uint16)


def padded_segments(model: RobotModel, q: ArrayLike, padding: float = 0.0,
                    padding_per_link: Mapping[str, float] | None = None,
                    table: Mapping[str, Segment] | None = None,
                    poses: Mapping[str, Array] | None = None) -> LinkSegments:
    """The robot's bounding segments at ``q`` (all joints) with padded radii."""
    table = table if table is not None else model.config.segments
    seg = model.segments(q, table, poses)
    pad = resolve_padding(seg.names, seg.links, padding, padding_per_link)
    return LinkSegments(seg.names, seg.links, segment_codes(model, seg.links),
                        np.ascontiguousarray(seg.ends, dtype=float),
                        np.asarray(seg.radii, dtype=float) + pad,
                        np.array([table[n].fitted for n in seg.names], dtype=bool), pad)


class SegmentPlan:
    """:func:`padded_segments` for one table and padding, with everything that does not
    depend on q worked out once (names, codes, padded radii, where each end's link
    sits in the model's pose array): :meth:`at` gives the same values."""

    def __init__(self, model: RobotModel, padding: float = 0.0,
                 padding_per_link: Mapping[str, float] | None = None,
                 table: Mapping[str, Segment] | None = None) -> None:
        table = table if table is not None else model.config.segments
        self.model = model
        rest = padded_segments(model, np.zeros(model.n), padding, padding_per_link, table)
        self.names, self.links, self.codes, self.radii = (rest.names, rest.links,
                                                           rest.codes, rest.radii)
        self.fitted, self.padding = rest.fitted, rest.padding
        row = {ln: i for i, ln in enumerate(model.tree_links)}
        self._rows = np.array([[row[s.link], row[s.end]] for s in table.values()],
                              dtype=np.intp).reshape(-1, 2)
        self._points = np.array([[s.offset, s.end_offset] for s in table.values()],
                                dtype=float).reshape(-1, 2, 3)
        self._at_origins = not np.any(self._points)

    def at(self, q: ArrayLike) -> LinkSegments:
        """The padded segments at ``q`` (all joints)."""
        poses = self.model.link_pose_array(q)
        if self._at_origins:
            ends = np.ascontiguousarray(poses[self._rows, :3, 3])
        else:
            T = poses[self._rows]
            ends = np.ascontiguousarray(np.einsum("kjab,kjb->kja", T[..., :3, :3], self._points)
                                        + T[..., :3, 3])
        return LinkSegments(self.names, self.links, self.codes, ends, self.radii.copy(),
                            self.fitted, self.padding)
