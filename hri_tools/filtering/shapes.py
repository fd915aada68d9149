"""The three bounding-shape methods behind one interface (§4.3.1).

Every shape set stores its shapes segment after segment (``segment`` is sorted), so
"the last shape that contains a point" also names the highest-index segment that
contains it; both the reference and the fast path label a robot point with that
segment's link (the segment table lists each chain from base to tip: where shapes
overlap at a joint, the more distal link owns the point).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from hri_tools.filtering.cylinders import Cylinders, build_cylinders
from hri_tools.filtering.ellipsoids import Ellipsoids, build_ellipsoids
from hri_tools.filtering.errors import FilterError
from hri_tools.filtering.segments import LinkSegments
from hri_tools.filtering.spheres import Spheres, build_spheres

Array = NDArray[np.float64]

METHODS = ("spheres", "cylinders", "ellipsoids")


class ShapeSet(Protocol):
    """What every method's shapes provide."""

    method: str
    lam: int
    segment: NDArray[np.intp]
    seg_ends: Array
    codes: NDArray[np.uint16]

    @property
    def n_shapes(self) -> int: ...

    @property
    def per_segment(self) -> int: ...

    def contains(self, points: Array, s: int) -> NDArray[np.bool_]: ...

    def enlarged(self, margin: float) -> ShapeSet: ...

    def aabb(self, T: Array) -> tuple[Array, Array]: ...

    def extent(self) -> Array: ...


_BUILDERS: dict[str, Callable[[LinkSegments, int], Spheres | Cylinders | Ellipsoids]] = {
    "spheres": build_spheres,
    "cylinders": build_cylinders,
    "ellipsoids": build_ellipsoids,
}


def check_method(method: str) -> str:
    """``method`` if it is one of :data:`METHODS`, else :class:`FilterError`."""
    if method not in _BUILDERS:
        raise FilterError(f"unknown filter method {method!r} (methods: {', '.join(METHODS)})")
    return method


def build_shapes(method: str, segs: LinkSegments, lam: int = 5,
                 cylinder_caps: bool = False) -> ShapeSet:
    """The shapes of ``method`` around every segment, λ = ``lam`` per link
    (``cylinder_caps``: see :func:`cylinders.build_cylinders`)."""
    check_method(method)
    if isinstance(lam, bool) or not isinstance(lam, int | np.integer) or lam < 1:
        raise FilterError(f"lam (λ, shapes per link) must be a positive integer, got {lam!r}")
    if method == "cylinders":
        return build_cylinders(segs, int(lam), cylinder_caps)
    return _BUILDERS[method](segs, int(lam))
