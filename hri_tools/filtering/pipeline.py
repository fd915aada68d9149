"""Robot removal end to end: depth → cloud (4.12) → shapes at q → removal → reach crop.

:class:`RobotFilter` holds the method and its parameters for one robot; calling it
on a depth frame gives a :class:`FilterResult` whose label image accounts for every
pixel (codes in :mod:`labels`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.config import Config, Segment
from hri_tools.filtering import fast
from hri_tools.filtering import labels as lab
from hri_tools.filtering.errors import FilterError
from hri_tools.filtering.obstacles import ObstaclePoints, obstacle_points
from hri_tools.filtering.reach import Workspace, crop_floor, workspace_ball
from hri_tools.filtering.reference import label_reference
from hri_tools.filtering.segments import LinkSegments, SegmentPlan, resolve_padding
from hri_tools.filtering.shapes import ShapeSet, build_shapes, check_method
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.robot import RobotModel
from hri_tools.sensing.cloud import Cloud, check_inputs, depth_to_cloud
from hri_tools.sensing.noise import MAX_RANGE, MIN_RANGE
from hri_tools.sensing.parallel import resolve_threads

Array = NDArray[np.float64]


@dataclass(frozen=True)
class FilterResult:
    """Labels (H, W) uint16 of one frame, with the cloud and shapes they came from."""

    labels: lab.Labels
    cloud: Cloud
    shapes: ShapeSet

    @property
    def robot_mask(self) -> NDArray[np.bool_]:
        """Pixels removed as robot."""
        return lab.robot_mask(self.labels)

    def kept_points(self) -> Array:
        """Obstacle points kept (N, 3), base frame, row-major pixel order."""
        return self.cloud.points[self.labels == lab.KEPT]

    def removed_points(self) -> Array:
        """Points removed as robot (N, 3)."""
        return self.cloud.points[self.robot_mask]

    def counts(self) -> dict[str, int]:
        """Pixels per label class."""
        return lab.counts(self.labels)


class RobotFilter:
    """One method (spheres, cylinders, ellipsoids) with λ, padding and reach crop.

    ``threads``: threads of the compiled kernels (default 1; see
    :mod:`hri_tools.sensing.parallel`). ``cylinder_caps``: see
    :func:`cylinders.build_cylinders`.
    """

    def __init__(self, model: RobotModel, method: str = "spheres", lam: int = 5,
                 padding: float = 0.0, padding_per_link: Mapping[str, float] | None = None,
                 reach_margin: float | None = 0.6, workspace: bool = True,
                 min_range: float = MIN_RANGE, max_range: float = MAX_RANGE,
                 table: Mapping[str, Segment] | None = None,
                 cylinder_caps: bool = False, threads: int | None = None,
                 min_height: float = 0.0) -> None:
        self.model = model
        self.cylinder_caps = bool(cylinder_caps)
        self.threads = resolve_threads(threads)
        self.method = check_method(method)
        self.lam = lam
        self.table = dict(table if table is not None else model.config.segments)
        self.padding = float(padding)
        self.padding_per_link = dict(padding_per_link or {})
        names = tuple(self.table)
        links = tuple(s.link for s in self.table.values())
        resolve_padding(names, links, self.padding, self.padding_per_link)
        if reach_margin is not None and reach_margin < 0:
            raise FilterError(f"reach margin {reach_margin!r} m must be ≥ 0")
        if not 0.0 < min_range < max_range:
            raise FilterError(f"range gate [{min_range}, {max_range}] m is not valid")
        self._plan = SegmentPlan(model, self.padding, self.padding_per_link, self.table)
        self.obstacle_buffers: tuple | None = None  # :mod:`obstacles` output buffers
        self.pose_cache: tuple | None = None  # :mod:`obstacles`: what T_bd and the camera give
        self.reach_margin = reach_margin
        self.min_height = float(min_height)
        self.min_range = float(min_range)
        self.max_range = float(max_range)
        rest = self.shapes(np.zeros(model.n))
        self.workspace: Workspace | None = (
            workspace_ball(model, self.table, rest.extent()) if workspace else None)

    @classmethod
    def from_config(cls, model: RobotModel, config: Config, method: str | None = None,
                    **kwargs: object) -> RobotFilter:
        """A filter with the ``filter`` and ``sensor`` sections of a configuration."""
        f = config.filter
        kwargs = {"cylinder_caps": f.cylinder_caps, "workspace": f.workspace,
                  "threads": f.threads, "min_height": f.min_height, **kwargs}
        return cls(model, method or f.method, f.lam, f.padding, f.padding_per_link,
                   f.reach_margin, min_range=config.sensor.min_range,
                   max_range=config.sensor.max_range, table=config.robot.segments,
                   **kwargs)  # type: ignore[arg-type]

    def segments(self, q: ArrayLike) -> LinkSegments:
        """Padded segments at ``q`` (all joints of the model)."""
        return self._plan.at(q)

    def shapes(self, q: ArrayLike) -> ShapeSet:
        """The method's shapes at ``q``."""
        return build_shapes(self.method, self.segments(q), self.lam, self.cylinder_caps)

    def label_cloud(self, cloud: Cloud, camera: PinholeCamera, T_bd: ArrayLike, q: ArrayLike,
                    reference: bool = False,
                    out: lab.Labels | None = None) -> tuple[lab.Labels, ShapeSet]:
        """Label image of an organised base-frame cloud seen by ``camera`` at ``T_bd``;
        ``reference=True`` uses the brute-force reference instead of the fast path."""
        T = np.asarray(T_bd, dtype=float)
        shapes = self.shapes(q)
        enlarged = shapes.enlarged(self.reach_margin) if self.reach_margin is not None else None
        if reference:
            labels = label_reference(cloud, shapes, enlarged, self.workspace)
            crop_floor(labels, cloud.points, self.min_height)
        else:
            labels = fast.initial_labels(cloud, out, self.threads)
            fast.classify(cloud, labels, shapes, enlarged, self.workspace, camera, T,
                          self.min_range, self.max_range, self.min_height, self.threads)
        return labels, shapes

    def obstacles(self, depth: ArrayLike, camera: PinholeCamera, T_bd: ArrayLike,
                  q: ArrayLike, with_robot: bool = False) -> ObstaclePoints:
        """Only the kept points of a frame (and the robot pixels' count, or points),
        without the organised cloud and label image: :mod:`obstacles`."""
        return obstacle_points(self, depth, camera, T_bd, q, with_robot)

    def robot_points(self, points: ArrayLike, camera: PinholeCamera, T_bd: ArrayLike,
                     q: ArrayLike) -> NDArray[np.bool_]:
        """Per base-frame point (N, 3), whether the robot at ``q`` contains it (e.g. a
        second robot configuration tested on the points a first filtering kept)."""
        return fast.robot_points(np.asarray(points, dtype=float), self.shapes(q), camera,
                                 np.asarray(T_bd, dtype=float), self.min_range,
                                 self.max_range)

    def __call__(self, depth: ArrayLike, camera: PinholeCamera, T_bd: ArrayLike, q: ArrayLike,
                 reference: bool = False, out: FilterResult | None = None) -> FilterResult:
        """Filter one depth frame (uint16 mm or float m) at joint configuration ``q``.

        ``camera``: a pinhole, or a :class:`~hri_tools.geometry.distortion.DistortedCamera`
        whose ray table back-projects the pixels (``docs/filtering.md``, depth encodings
        and lens distortion). ``T_bd``: pose of the depth optical frame in the base frame.

        ``out``: a previous result whose cloud and label buffers are overwritten (saves
        the allocation per frame; that result is no longer valid afterwards).
        """
        d, T = check_inputs(depth, camera, T_bd)
        roi = None
        if self.workspace is not None and self.reach_margin is not None:
            roi = (self.workspace.centre, self.workspace.radius)
        cloud = depth_to_cloud(d, camera, T, self.min_range, self.max_range,
                               out=out.cloud if out is not None else None,
                               threads=self.threads, roi=roi)
        labels, shapes = self.label_cloud(cloud, camera, T, q, reference,
                                          out=out.labels if out is not None else None)
        return FilterResult(labels, cloud, shapes)
