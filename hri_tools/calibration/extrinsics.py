"""Camera extrinsics: T_bc, T_cd and T_bd = T_bc T_cd, (4.10)-(4.11), and their file format.

The file (YAML or JSON by suffix; schema in docs/calibration.md) is what
``hri filter`` and ``hri replay`` read: ``load_extrinsics(path).T_bd`` is the
depth camera's pose in the base frame. Transforms are written as translation (m)
+ unit quaternion (w, x, y, z; scalar first, Appendix B) + the 4×4 matrix; the
reader checks that they agree (the matrix, when given, is taken at full
precision) and that T_bd = T_bc T_cd.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from hri_tools import __version__
from hri_tools.atomic import write_text
from hri_tools.calibration import so3
from hri_tools.calibration.covariance import compose_covariance, sigmas
from hri_tools.calibration.errors import ExtrinsicsError
from hri_tools.errors import short
from hri_tools.geometry import quaternion
from hri_tools.geometry.transforms import homogeneous

Array = NDArray[np.float64]

FORMAT = "hri-extrinsics"
VERSION = 1
BASE_FRAME = "base_link"
RGB_FRAME = "camera_rgb_optical_frame"
DEPTH_FRAME = "camera_depth_optical_frame"
TOL = 1e-6
#: Largest magnitude of a translation (m) or a calibration figure: beyond it, a typo.
MAX_ABS = 1e3


def t_cd_from_offset(offset: ArrayLike = (0.025, 0.0, 0.0)) -> Array:
    """T_cd: pose of the depth frame in the RGB frame, a pure offset (m), no rotation."""
    return homogeneous(np.eye(3), np.asarray(offset, dtype=float))


@dataclass(frozen=True)
class Extrinsics:
    """T_bc (RGB optical frame in base), T_cd (depth in RGB), optional 6×6 covariance of
    T_bc over (δp [m], δθ [rad]), R = exp(Q(δθ)) R̂, and where the estimate came from."""

    T_bc: Array
    T_cd: Array
    covariance_bc: Array | None = None
    solver: str = ""
    rms_mm: float = float("nan")
    n_observations: int = 0
    n_inliers: int = 0
    source: str = ""

    @property
    def T_bd(self) -> Array:
        """T_bd = T_bc T_cd: p_bd = p_bc + R_bc p_cd (4.10), R_bd = R_bc R_cd (4.11)."""
        return self.T_bc @ self.T_cd

    @property
    def covariance_bd(self) -> Array | None:
        """Covariance of T_bd with T_cd exact."""
        if self.covariance_bc is None:
            return None
        return compose_covariance(self.covariance_bc, self.T_bc[:3, :3], self.T_cd[:3, 3])


def _f(x: float) -> float:
    return float(x) + 0.0  # −0.0 → 0.0 for stable text


def _transform_dict(T: Array, parent: str, child: str) -> dict[str, Any]:
    q = quaternion.from_matrix(T[:3, :3])
    return {"parent": parent, "child": child,
            "translation": [_f(v) for v in T[:3, 3]],
            "rotation_wxyz": [_f(v) for v in q],
            "matrix": [[_f(v) for v in row] for row in T]}


def _uncertainty(cov: Array) -> dict[str, Any]:
    s = sigmas(cov)
    return {"position_sigma_mm": [_f(v) for v in s.position_mm],
            "rotation_sigma_deg": [_f(v) for v in s.rotation_deg],
            "covariance": [[_f(v) for v in row] for row in cov]}


def to_dict(ext: Extrinsics) -> dict[str, Any]:
    """The file's content as a plain dict."""
    d: dict[str, Any] = {
        "format": FORMAT, "version": VERSION, "hri_version": __version__,
        "transforms": {
            "T_bc": _transform_dict(ext.T_bc, BASE_FRAME, RGB_FRAME),
            "T_cd": _transform_dict(ext.T_cd, RGB_FRAME, DEPTH_FRAME),
            "T_bd": _transform_dict(ext.T_bd, BASE_FRAME, DEPTH_FRAME),
        },
    }
    if ext.covariance_bc is not None:
        cov_bd = ext.covariance_bd
        assert cov_bd is not None
        d["uncertainty"] = {"T_bc": _uncertainty(ext.covariance_bc), "T_bd": _uncertainty(cov_bd)}
    d["calibration"] = {"solver": ext.solver,
                        "rms_mm": None if math.isnan(ext.rms_mm) else _f(ext.rms_mm),
                        "n_observations": int(ext.n_observations),
                        "n_inliers": int(ext.n_inliers), "source": ext.source}
    return d


def save_extrinsics(path: str | Path, ext: Extrinsics) -> Path:
    """Write ``ext`` atomically as YAML (.yaml, .yml) or JSON (.json)."""
    p = Path(path)
    d = to_dict(ext)
    suffix = p.suffix.lower()
    if suffix in (".yaml", ".yml"):
        text = yaml.safe_dump(d, sort_keys=False, default_flow_style=None, width=100)
    elif suffix == ".json":
        text = json.dumps(d, indent=2) + "\n"
    else:
        raise ExtrinsicsError(f"{p}: extrinsics file must end in .yaml, .yml or .json")
    return write_text(p, text)


def _vector(d: Any, key: str, n: int, where: str) -> Array:
    if not isinstance(d, dict) or key not in d:
        raise ExtrinsicsError(f"{where}: missing {key}")
    try:
        v = np.asarray(d[key], dtype=float)
    except (TypeError, ValueError):
        raise ExtrinsicsError(f"{where}.{key}: not a list of numbers") from None
    except OverflowError:
        raise ExtrinsicsError(f"{where}.{key}: expected {n} finite numbers") from None
    if v.shape != (n,) or not np.all(np.isfinite(v)) or np.any(np.abs(v) > MAX_ABS):
        raise ExtrinsicsError(f"{where}.{key}: expected {n} finite numbers within "
                              f"±{MAX_ABS:g}")
    return v


def _transform(d: Any, where: str, parent: str, child: str) -> Array:
    if not isinstance(d, dict):
        raise ExtrinsicsError(f"{where}: expected a mapping")
    for key, want in (("parent", parent), ("child", child)):
        if key in d and d[key] != want:
            raise ExtrinsicsError(f"{where}.{key}: expected {want!r}, got {short(d[key])}")
    t = _vector(d, "translation", 3, where)
    q = _vector(d, "rotation_wxyz", 4, where)
    if abs(np.linalg.norm(q) - 1.0) > TOL:
        raise ExtrinsicsError(f"{where}.rotation_wxyz: not a unit quaternion "
                              f"(norm {np.linalg.norm(q):.9g})")
    T = homogeneous(quaternion.to_matrix(q / np.linalg.norm(q)), t)
    if "matrix" in d:
        try:
            M = np.asarray(d["matrix"], dtype=float)
        except (TypeError, ValueError):
            raise ExtrinsicsError(f"{where}.matrix: not a 4×4 list of numbers") from None
        if M.shape != (4, 4) or not np.allclose(M, T, atol=TOL):
            raise ExtrinsicsError(f"{where}.matrix: disagrees with translation and "
                                  "rotation_wxyz")
        if not so3.is_rotation(M[:3, :3], 1e-9) or not np.array_equal(M[3], [0, 0, 0, 1]):
            raise ExtrinsicsError(f"{where}.matrix: not a rigid transform")
        return M  # full precision: a round trip gives the same bytes
    return T


def from_dict(d: Any, where: str = "extrinsics") -> Extrinsics:
    """Validate a dict read from an extrinsics file."""
    if not isinstance(d, dict):
        raise ExtrinsicsError(f"{where}: top level must be a mapping")
    if d.get("format") != FORMAT:
        raise ExtrinsicsError(f"{where}: format must be {FORMAT!r}, "
                              f"got {short(d.get('format'))}")
    if d.get("version") != VERSION:
        raise ExtrinsicsError(f"{where}: unsupported version {short(d.get('version'))} "
                              f"(expected {VERSION})")
    tf = d.get("transforms")
    if not isinstance(tf, dict) or "T_bc" not in tf or "T_cd" not in tf:
        raise ExtrinsicsError(f"{where}: transforms must give T_bc and T_cd")
    T_bc = _transform(tf["T_bc"], f"{where}: transforms.T_bc", BASE_FRAME, RGB_FRAME)
    T_cd = _transform(tf["T_cd"], f"{where}: transforms.T_cd", RGB_FRAME, DEPTH_FRAME)
    if "T_bd" in tf:
        T_bd = _transform(tf["T_bd"], f"{where}: transforms.T_bd", BASE_FRAME, DEPTH_FRAME)
        if not np.allclose(T_bd, T_bc @ T_cd, atol=TOL):
            raise ExtrinsicsError(f"{where}: transforms.T_bd is not T_bc T_cd (4.10)-(4.11)")
    cov = None
    unc = d.get("uncertainty")
    if isinstance(unc, dict) and isinstance(unc.get("T_bc"), dict) \
            and "covariance" in unc["T_bc"]:
        try:
            cov = np.asarray(unc["T_bc"]["covariance"], dtype=float)
        except (TypeError, ValueError):
            cov = None
        if cov is None or cov.shape != (6, 6) or not np.all(np.isfinite(cov)):
            raise ExtrinsicsError(f"{where}: uncertainty.T_bc.covariance must be 6×6 numbers")
    cal = d.get("calibration") or {}
    if not isinstance(cal, dict):
        raise ExtrinsicsError(f"{where}: calibration must be a mapping")
    rms = cal.get("rms_mm")
    try:
        rms_mm = float("nan") if rms is None else float(rms)
        counts = [int(cal.get(k, 0)) for k in ("n_observations", "n_inliers")]
    except (TypeError, ValueError, OverflowError):
        raise ExtrinsicsError(f"{where}: calibration: rms_mm, n_observations and n_inliers "
                              "must be numbers") from None
    if not (rms is None or 0 <= rms_mm < MAX_ABS) or not all(0 <= c < 2**31 for c in counts):
        raise ExtrinsicsError(f"{where}: calibration: rms_mm, n_observations and n_inliers "
                              "must be finite and ≥ 0")
    return Extrinsics(T_bc, T_cd, cov, str(cal.get("solver", ""))[:200], rms_mm, counts[0],
                      counts[1], str(cal.get("source", ""))[:500])


def load_extrinsics(path: str | Path) -> Extrinsics:
    """Read and validate an extrinsics file (YAML or JSON)."""
    from hri_tools import yaml_io

    p = Path(path)
    try:  # capped size, strict UTF-8; YAML without aliases, bounded depth
        text = yaml_io.read_text(p, max_bytes=1024 * 1024)
        if p.suffix.lower() == ".json":
            try:
                data = json.loads(text)
            except (json.JSONDecodeError, RecursionError, ValueError):
                raise ExtrinsicsError(f"{p}: not valid JSON") from None
        else:
            data = yaml_io.loads(text, source=p)
    except yaml_io.YamlError as exc:
        raise ExtrinsicsError(str(exc)) from None
    return from_dict(data, str(p))


def from_solution(R: Array, p: Array, T_cd: Array, covariance: Array | None = None, *,
                  solver: str = "", rms_mm: float = float("nan"), n_observations: int = 0,
                  n_inliers: int = 0, source: str = "") -> Extrinsics:
    """Extrinsics from an estimate (R_bc, p_bc); R is re-orthonormalised first."""
    R = np.asarray(R, dtype=float)
    if not so3.is_rotation(R, 1e-6):
        raise ExtrinsicsError("estimate is not a rotation")
    U, _, Vt = np.linalg.svd(R)
    Rn = U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt)]) @ Vt
    return Extrinsics(homogeneous(Rn, p), np.asarray(T_cd, dtype=float), covariance, solver,
                      rms_mm, n_observations, n_inliers, source)
