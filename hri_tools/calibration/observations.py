"""Calibration observations: pairs (p_b, p_c) of (4.2), and loading them from CSV/JSON.

A file row gives the target's base-frame position either directly (``x_b, y_b,
z_b``) or as joint angles (one column per URDF joint that moves the target
link, rad), and its RGB-camera-frame position either directly (``x_c, y_c, z_c``,
m) or as a detection (``u, v, area``: centroid and area in px, turned into a
position by an area model). Optional: ``stamp`` (s), ``label``, and either per-axis 1σ
``sigma_x_c, sigma_y_c, sigma_z_c`` (m, camera frame) or the whole camera-frame
covariance ``cov_xx_c, cov_xy_c, cov_xz_c, cov_yy_c, cov_yz_c, cov_zz_c`` (m², what
``--save-observations`` writes, so that a saved file gives every solver the weights
of the log it came from). See docs/calibration.md.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.atomic import write_text
from hri_tools.calibration import depth_models, noise
from hri_tools.calibration.errors import ObservationError
from hri_tools.calibration.kinematics import target_positions
from hri_tools.errors import short
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.robot.model import RobotModel

Array = NDArray[np.float64]

BASE_COLUMNS = ("x_b", "y_b", "z_b")
CAMERA_COLUMNS = ("x_c", "y_c", "z_c")
PIXEL_COLUMNS = ("u", "v", "area")
SIGMA_COLUMNS = ("sigma_x_c", "sigma_y_c", "sigma_z_c")
#: The upper triangle of a camera-frame covariance (m²), row by row.
COV_COLUMNS = ("cov_xx_c", "cov_xy_c", "cov_xz_c", "cov_yy_c", "cov_yz_c", "cov_zz_c")
_UPPER = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


@dataclass(frozen=True)
class Observations:
    """N calibration points: base-frame ``p_base`` (from FK) and RGB-frame ``p_cam``
    (m), optional camera-frame covariances ``cov_cam`` (N, 3, 3) (m²), stamps (s)
    and labels naming each point (frame index, file row)."""

    p_base: Array
    p_cam: Array
    cov_cam: Array | None = None
    stamps: Array | None = None
    labels: tuple[str, ...] = ()
    source: str = "observations"
    pixels: Array | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        pb = np.asarray(self.p_base, dtype=float)
        pc = np.asarray(self.p_cam, dtype=float)
        if pb.ndim != 2 or pb.shape[1] != 3 or pc.shape != pb.shape:
            raise ObservationError(f"{self.source}: p_base and p_cam must both be (N, 3), "
                                   f"got {pb.shape} and {pc.shape}")
        if not (np.all(np.isfinite(pb)) and np.all(np.isfinite(pc))):
            raise ObservationError(f"{self.source}: positions must be finite")
        n = len(pb)
        object.__setattr__(self, "p_base", pb)
        object.__setattr__(self, "p_cam", pc)
        if self.cov_cam is not None:
            cov = np.asarray(self.cov_cam, dtype=float)
            if cov.shape != (n, 3, 3) or not np.all(np.isfinite(cov)):
                raise ObservationError(f"{self.source}: cov_cam must be finite (N, 3, 3)")
            object.__setattr__(self, "cov_cam", cov)
        stamps = np.arange(n, dtype=float) if self.stamps is None else \
            np.asarray(self.stamps, dtype=float).reshape(-1)
        if stamps.shape != (n,):
            raise ObservationError(f"{self.source}: expected {n} stamps, got {stamps.shape[0]}")
        object.__setattr__(self, "stamps", stamps)
        labels = self.labels or tuple(str(i + 1) for i in range(n))
        if len(labels) != n:
            raise ObservationError(f"{self.source}: expected {n} labels, got {len(labels)}")
        object.__setattr__(self, "labels", tuple(labels))

    def __len__(self) -> int:
        return len(self.p_base)

    def subset(self, mask: NDArray[Any]) -> Observations:
        """The observations selected by a boolean mask or index array."""
        idx = np.arange(len(self))[mask]
        return Observations(self.p_base[idx], self.p_cam[idx],
                            None if self.cov_cam is None else self.cov_cam[idx],
                            self.stamps[idx], tuple(self.labels[i] for i in idx), self.source,
                            None if self.pixels is None else self.pixels[idx])


# ------------------------------------------------------------------ loading
def _num(value: Any, where: str, row: int, col: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ObservationError(f"{where}: row {row}, column {col}: not a number: "
                               f"{short(value)}") from None
    if not np.isfinite(x):
        raise ObservationError(f"{where}: row {row}, column {col}: not finite: "
                               f"{short(value)}")
    return x


def _read_rows(path: Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    from hri_tools import yaml_io

    try:  # capped size, strict UTF-8 (the one reader of text inputs)
        text = yaml_io.read_text(path, max_bytes=64 * 1024 * 1024)
    except yaml_io.YamlError as exc:
        raise ObservationError(str(exc)) from None
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ObservationError(f"{path}: not valid JSON (line {exc.lineno})") from None
        except (RecursionError, ValueError):  # nested too deep; a number too long
            raise ObservationError(f"{path}: not valid JSON (nested too deep or a number "
                                   "too long)") from None
        meta: dict[str, Any] = {}
        if isinstance(data, dict):
            meta = {k: v for k, v in data.items() if k != "observations"}
            data = data.get("observations")
        if not isinstance(data, list) or not all(isinstance(r, dict) for r in data):
            raise ObservationError(f"{path}: expected a list of observation objects "
                                   "(or {\"observations\": [...]})")
        rows = []
        for r in data:
            flat = dict(r)
            joints = flat.pop("joints", None)
            if isinstance(joints, dict):
                flat.update(joints)
            rows.append(flat)
        return rows, meta
    if path.suffix.lower() != ".csv":
        raise ObservationError(f"{path}: observations must be a .csv or .json file")
    reader = csv.DictReader(line for line in text.splitlines() if not line.startswith("#"))
    if reader.fieldnames is None:
        raise ObservationError(f"{path}: empty CSV (a header row is needed)")
    rows = [{k.strip(): v for k, v in r.items() if k is not None and v not in (None, "")}
            for r in reader]
    return rows, {}


def _camera_from(meta: Mapping[str, Any], where: str) -> PinholeCamera | None:
    cam = meta.get("camera")
    if cam is None:
        return None
    try:
        return PinholeCamera(int(cam["width"]), int(cam["height"]), float(cam["fx"]),
                             float(cam["fy"]), float(cam["cx"]), float(cam["cy"]))
    except (KeyError, TypeError, ValueError):
        raise ObservationError(f"{where}: camera needs width, height, fx, fy, cx, cy") from None


def _columns(rows: Sequence[Mapping[str, Any]], cols: Sequence[str], where: str) -> Array | None:
    """Values of ``cols`` (N, k) if every row has all of them; None if no row has any."""
    have = [all(c in r for c in cols) for r in rows]
    if not any(any(c in r for c in cols) for r in rows):
        return None
    if not all(have):
        i = have.index(False)
        missing = [c for c in cols if c not in rows[i]]
        raise ObservationError(f"{where}: row {i + 1}: missing {', '.join(missing)}")
    return np.array([[_num(r[c], where, i + 1, c) for c in cols] for i, r in enumerate(rows)])


def load_observations(path: str | Path, *, robot: RobotModel | None = None,
                      target_link: str = "arm_left_target", camera: PinholeCamera | None = None,
                      radius: float = 0.04, reference: depth_models.AreaReference | None = None,
                      area_model: str = "exact", noise_model: noise.NoiseModel | None = None
                      ) -> Observations:
    """Read observations from a CSV or JSON file (see the module docstring).

    Detections (u, v, area) become positions by the ``area_model``: ``exact``
    (:func:`depth_models.target_from_area_exact`) or ``printed`` ((4.4)-(4.5) with
    ``reference``, default :func:`depth_models.reference_from_radius`). A JSON
    file may carry ``camera``, ``target_radius`` and ``reference`` itself.
    """
    p = Path(path)
    where = str(p)
    rows, meta = _read_rows(p)
    if not rows:
        raise ObservationError(f"{where}: no observations")
    nm = noise_model or noise.NoiseModel()
    camera = _camera_from(meta, where) or camera
    radius = float(meta.get("target_radius", radius))
    if "reference" in meta:
        ref = meta["reference"]
        try:
            reference = depth_models.AreaReference(float(ref["area_px"]), float(ref["depth_m"]))
        except (KeyError, TypeError, ValueError):
            raise ObservationError(f"{where}: reference needs area_px and depth_m") from None

    p_base = _columns(rows, BASE_COLUMNS, where)
    if p_base is None:
        if robot is None:
            raise ObservationError(f"{where}: no x_b, y_b, z_b columns and no robot model "
                                   "for joint angles")
        numeric = [{k: _num(v, where, i + 1, k) for k, v in r.items()
                    if k in robot.joint_names} for i, r in enumerate(rows)]
        if not any(numeric):
            raise ObservationError(f"{where}: need base positions (x_b, y_b, z_b) or joint "
                                   f"angles (columns named like {robot.joint_names[0]})")
        p_base = target_positions(robot, numeric, target_link, where)

    p_cam = _columns(rows, CAMERA_COLUMNS, where)
    pixels = _columns(rows, PIXEL_COLUMNS, where)
    sigmas = _columns(rows, SIGMA_COLUMNS, where)
    cov = None
    if p_cam is None:
        if pixels is None:
            raise ObservationError(f"{where}: need camera-frame positions (x_c, y_c, z_c) or "
                                   "detections (u, v, area)")
        if camera is None:
            raise ObservationError(f"{where}: detections (u, v, area) need RGB intrinsics")
        if np.any(pixels[:, 2] <= 0):
            i = int(np.argmax(pixels[:, 2] <= 0))
            raise ObservationError(f"{where}: row {i + 1}, column area: must be positive")
        if area_model == "exact":
            p_cam = depth_models.target_from_area_exact(camera, pixels[:, 0], pixels[:, 1],
                                                        pixels[:, 2], radius)
        elif area_model == "printed":
            ref = reference or depth_models.reference_from_radius(camera, radius)
            p_cam = depth_models.target_from_area(camera, pixels[:, 0], pixels[:, 1],
                                                  pixels[:, 2], ref)
        else:
            raise ObservationError(f"area model {area_model!r}: expected exact or printed")
        cov = noise.area_covariance(camera, p_cam, pixels[:, 2], nm)
    elif camera is not None:
        cov = noise.default_covariance(camera, p_cam, nm)
    full = _columns(rows, COV_COLUMNS, where)
    if sigmas is not None and full is not None:
        raise ObservationError(f"{where}: give sigma_*_c or cov_*_c, not both")
    if sigmas is not None:
        if np.any(sigmas <= 0):
            raise ObservationError(f"{where}: sigma_*_c must be positive")
        cov = np.zeros((len(rows), 3, 3))
        cov[:, [0, 1, 2], [0, 1, 2]] = sigmas**2
    if full is not None:
        cov = _covariances(full, where)
    stamps = _columns(rows, ("stamp",), where)
    labels = tuple(str(r.get("label", i + 1)) for i, r in enumerate(rows))
    return Observations(p_base, p_cam, cov, None if stamps is None else stamps[:, 0], labels,
                        where, pixels)


#: The least ratio of a covariance's smallest eigenvalue to its largest: the solvers
#: whiten by its Cholesky factor, which below this amplifies rounding beyond use.
MIN_EIGEN_RATIO = 1e-12


def _covariances(full: Array, where: str) -> Array:
    """(N, 3, 3) symmetric covariances from the :data:`COV_COLUMNS` rows, each positive
    definite and not near singular (:data:`MIN_EIGEN_RATIO`), the first row that is
    not named."""
    cov = np.zeros((len(full), 3, 3))
    for k, (i, j) in enumerate(_UPPER):
        cov[:, i, j] = cov[:, j, i] = full[:, k]
    eig = np.linalg.eigvalsh(cov)  # ascending, per row
    bad = (eig[:, 0] <= 0) | (eig[:, 0] <= MIN_EIGEN_RATIO * eig[:, 2])
    if bad.any():
        n = int(np.argmax(bad))
        what = "is not positive definite" if eig[n, 0] <= 0 else \
            f"is near singular (eigenvalues {eig[n, 0]:.3g} to {eig[n, 2]:.3g} m²)"
        raise ObservationError(f"{where}: row {n + 1}: cov_*_c {what}")
    return cov


def save_observations_csv(path: str | Path, obs: Observations) -> Path:
    """Write ``obs`` as a CSV (label, stamp, x_b..z_c, and the camera-frame covariance
    when ``obs`` has one), atomically; every value as ``repr`` writes it, so that
    :func:`load_observations` reads the same floats back."""
    cov = obs.cov_cam
    cols = ["label", "stamp", *BASE_COLUMNS, *CAMERA_COLUMNS,
            *(COV_COLUMNS if cov is not None else ())]
    lines = [",".join(cols)]
    for i in range(len(obs)):
        vals = [obs.labels[i], repr(float(obs.stamps[i])),
                *(repr(float(x)) for x in obs.p_base[i]), *(repr(float(x)) for x in obs.p_cam[i])]
        if cov is not None:
            vals += [repr(float(cov[i, a, b])) for a, b in _UPPER]
        lines.append(",".join(vals))
    return write_text(path, "\n".join(lines) + "\n")
