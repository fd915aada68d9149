"""Checks of the values handed to :class:`~hri_tools.logs.writer.LogWriter` (one clear
:class:`LogWriteError` naming the topic and field, before anything is written).

Values are checked with the readers' own functions (:mod:`hri_tools.logs.validate`),
so that what the writer accepts, ``hri doctor`` and every reader accept: a refused
value raises :class:`WriteValueError`. On the per-message paths (poses, joint
states) a vectorised screen with validate's caps lets the common case through and
hands anything else to validate, which decides.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import NamedTuple

import numpy as np

from hri_tools.logs import validate
from hri_tools.logs.cdr_encode import pose_values
from hri_tools.logs.errors import LogWriteError


class WriteValueError(LogWriteError):
    """A value refused by the check the readers apply (:mod:`hri_tools.logs.validate`):
    written, it would make the log fail ``hri doctor``. ``name`` says where (topic and
    which pose; ``topic`` its first part), ``field`` the field, ``detail`` what is wrong."""

    def __init__(self, name: str, field: str, detail: str) -> None:
        super().__init__(f"{name}: {field}: {detail}")
        self.name = name
        self.topic = name.partition(": ")[0]
        self.field = field
        self.detail = detail


def _as_read(name: str, check: Callable[..., None], *args: object) -> None:
    """``check(*args)`` (a :mod:`validate` function); its refusal as :class:`WriteValueError`."""
    try:
        check(*args)
    except validate.BadValueError as exc:
        raise WriteValueError(name, exc.field, exc.detail) from None


def check_string_map(name: str, data: Mapping[str, str]) -> dict[str, str]:
    """A metadata record ``name``'s map, every key and value a str."""
    out = {}
    for k, v in data.items():
        if not isinstance(k, str) or not isinstance(v, str):
            raise LogWriteError(f"metadata {name!r}: keys and values must be str, "
                                f"got {k!r}: {type(v).__name__}")
        out[k] = v
    return out


def check_image(name: str, array: np.ndarray, dtype: type, ndim: int, channels: int) -> None:
    """``array`` is ``dtype``, (H, W) when ``ndim`` is 2, else (H, W, ``channels``), of a
    size the readers accept (:func:`validate.image_size`)."""
    a = np.asarray(array)
    ok = a.dtype == np.dtype(dtype) and a.ndim == ndim and (ndim == 2 or a.shape[2] == channels)
    if not ok:
        want = "(H, W)" if ndim == 2 else f"(H, W, {channels})"
        raise LogWriteError(f"{name}: expected a {np.dtype(dtype).name} array {want}, "
                            f"got {a.dtype.name} {a.shape}")
    _as_read(name, validate.image_size, a.shape[1], a.shape[0])


class _Info(NamedTuple):
    width: int
    height: int
    K: np.ndarray
    d: np.ndarray
    P: np.ndarray
    R: np.ndarray


def check_camera_info(topic: str, *, width: int, height: int, K: np.ndarray, d: np.ndarray,
                      P: np.ndarray) -> None:
    """A ``CameraInfo`` (R = I) as the readers' :func:`validate.camera_info` accepts it:
    size within the cap, K, d, P finite, fx, fy > 0 (px)."""
    _as_read(topic, validate.camera_info, _Info(width, height, K, d, P, np.eye(3)))


def check_transform(name: str, T: np.ndarray) -> np.ndarray:
    """A 4x4 homogeneous transform or a (7,) ROS pose (x, y, z, qx, qy, qz, qw), returned as
    it is (a pose is copied, not renormalised: bit for bit, as ``hri convert`` needs);
    refused (:class:`WriteValueError`) where the readers would refuse the pose written
    (:func:`check_poses`)."""
    T = np.asarray(T, dtype=float)
    if T.shape not in ((4, 4), (7,)):
        raise LogWriteError(f"{name}: expected a 4x4 homogeneous transform or "
                            f"(x, y, z, qx, qy, qz, qw), got shape {T.shape}")
    check_poses(T[None], lambda i: name)
    return T


def check_poses(X: np.ndarray, where: Callable[[int], str]) -> None:
    """Every pose of ``X``, (N, 7) ROS poses or (N, 4, 4) transforms, passes the readers'
    :func:`validate.pose7` as it will be written (finite, |t| <= ``MAX_TRANSLATION_ABS``
    m, quaternion not zero); the first that does not raises :class:`WriteValueError`
    named ``where(i)``.

    A vectorised screen with pose7's bounds (a margin on the quaternion norm; for a
    transform: any entry of R or t beyond the translation cap, as a rotation's are
    within 1) picks the poses that might fail; pose7 itself decides on those.
    """
    n = len(X)
    with np.errstate(invalid="ignore", over="ignore"):
        finite = bool(np.isfinite(X).all())
        if X.ndim == 3:
            if not finite:
                bad = np.flatnonzero(~np.isfinite(X).reshape(n, 16).all(axis=1))
                raise WriteValueError(where(int(bad[0])), "matrix",
                                      "not finite (NaN or infinity)")
            big = np.abs(X[:, :3, :])
            if n == 0 or big.max() <= validate.MAX_TRANSLATION_ABS:
                return
            suspect = big.reshape(n, 12).max(axis=1) > validate.MAX_TRANSLATION_ABS
        else:
            t, q = X[:, :3], X[:, 3:]
            far = np.abs(t).max(axis=1, initial=0.0) > validate.MAX_TRANSLATION_ABS
            small = (q * q).sum(axis=1) < (2.0 * validate.MIN_QUATERNION_NORM) ** 2
            if finite and not far.any() and not small.any():
                return
            suspect = ~np.isfinite(X).all(axis=1) | far | small
    for i in np.flatnonzero(suspect):
        _as_read(where(int(i)), validate.pose7, np.array(pose_values(X[i])))


def check_transforms(topic: str, transforms: Sequence[tuple[str, str, np.ndarray]]
                     ) -> list[tuple[str, str, np.ndarray]]:
    """:func:`check_transform` of each (parent, child, T), in one array pass when the Ts
    have one shape."""
    transforms = list(transforms)
    try:
        X = np.asarray([T for _, _, T in transforms], dtype=float)
        ok = X.shape[1:] in ((4, 4), (7,))
    except ValueError:  # Ts of different shapes
        ok = False
    if not ok:
        return [(str(p), str(c), check_transform(f"{topic}: {p}->{c}", T))
                for p, c, T in transforms]
    check_poses(X, lambda i: f"{topic}: {transforms[i][0]}->{transforms[i][1]}")
    return [(str(p), str(c), X[i]) for i, (p, c, _) in enumerate(transforms)]


class _Joints(NamedTuple):
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def check_joint_arrays(topic: str, names: tuple[str, ...], arrays: Sequence[np.ndarray]
                       ) -> None:
    """position, velocity, effort (empty when absent) as the readers'
    :func:`validate.joint_state` accepts them: names distinct, values finite, |q| and
    |qdot| within the caps.

    At 500 Hz this runs per message: a screen passes the common case in three dot
    products (|x|² within validate's cap squared bounds every |x_i|; a NaN or an
    infinity fails every comparison); validate.joint_state decides on anything else.
    """
    pos, vel, eff = arrays
    fine = (float(pos @ pos) <= validate.MAX_JOINT_ABS ** 2
            and float(vel @ vel) <= validate.MAX_JOINT_VELOCITY_ABS ** 2
            and float(eff @ eff) < np.inf)
    if not fine or len(set(names)) != len(names):
        _as_read(topic, validate.joint_state, _Joints(names, pos, vel, eff))


def pointcloud_columns(topic: str, points: np.ndarray,
                       fields: Mapping[str, np.ndarray] | None) -> tuple[list[str], np.ndarray]:
    """Field names and the C-contiguous (N, 3 + extra) float32 data of a ``PointCloud2``:
    ``points`` float (N, 3) x, y, z, then each extra field (N,)."""
    P = np.asarray(points)
    if P.ndim != 2 or P.shape[1] != 3 or P.dtype.kind != "f":
        raise LogWriteError(f"{topic}: points must be a float (N, 3) array, "
                            f"got {P.dtype.name} {P.shape}")
    names = ["x", "y", "z"]
    columns = [P]
    for name, values in (fields or {}).items():
        col = np.asarray(values)
        if col.shape != (P.shape[0],):
            raise LogWriteError(f"{topic}: field {name!r} has shape {col.shape}, "
                                f"expected ({P.shape[0]},)")
        names.append(str(name))
        columns.append(col.reshape(-1, 1))
    data = np.ascontiguousarray(np.hstack(columns), dtype="<f4") if len(columns) > 1 \
        else np.ascontiguousarray(P, dtype="<f4")
    return names, data
