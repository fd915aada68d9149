"""The one configuration schema: robot, sensor, filter and controller parameters.

Defaults are the dissertation's values (method spec §3.5, §5, §7) and the
stand-in's choices. A user YAML file is merged over the defaults key by key;
unknown keys, wrong types, non-finite numbers (``.inf``, ``.nan``) and
out-of-range values raise :class:`ConfigError` naming the dotted key
(``controller.k_p``) and the range; sizes are capped (:data:`MAX_SHAPES`,
:data:`MAX_IMAGE_SIDE`). The file is read by :mod:`hri_tools.yaml_io` (no
aliases, bounded depth, UTF-8).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

# re-exported (their home is config_rules): MAX_SHAPES, ConfigError, check_lam
from hri_tools.config_rules import MAX_SHAPES as MAX_SHAPES
from hri_tools.config_rules import ConfigError as ConfigError
from hri_tools.config_rules import check_lam as check_lam
from hri_tools.config_rules import check_whole, profile_base, profile_defaults
from hri_tools.errors import short

#: Largest camera width or height (px).
MAX_IMAGE_SIDE = 4096
#: Smallest non-zero voxel (m): a finer grid buys nothing at the Kinect's resolution and
#: multiplies the cloud the controller sees (the voxel keys themselves overflow only
#: below about 2 µm over a 4 m scene; perception refuses that).
MIN_VOXEL = 1e-3


@dataclass(frozen=True)
class Range:
    """An allowed interval ``lo .. hi`` (``None``: unbounded), ends open or closed."""

    lo: float | None = None
    hi: float | None = None
    open_lo: bool = False
    open_hi: bool = False

    def __call__(self, v: float) -> bool:
        if self.lo is not None and (v <= self.lo if self.open_lo else v < self.lo):
            return False
        return not (self.hi is not None and (v >= self.hi if self.open_hi else v > self.hi))

    def __str__(self) -> str:
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.open_lo else '≥'} {self.lo:g}")
        if self.hi is not None:
            parts.append(f"{'<' if self.open_hi else '≤'} {self.hi:g}")
        return "must be " + " and ".join(parts)


_positive = Range(0.0, open_lo=True)
_non_negative = Range(0.0)


def _voxel(v: float) -> bool:
    return v == 0 or MIN_VOXEL <= v <= 1.0


_voxel.__doc__ = f"must be 0 (off) or {MIN_VOXEL:g} .. 1 m"


def _f(default: float, check: Any = None, doc: str = "") -> Any:
    return field(default=default, metadata={"check": check, "doc": doc})


@dataclass(frozen=True)
class Segment:
    """A bounding segment for filters and avoidance.

    From the point ``offset`` of ``link``'s frame to the point ``end_offset`` of
    ``end``'s frame (both default to the frame origins, which lie on joint axes, so
    the segment is rigid with ``link``), with ``radius`` (m) around the axis. Shapes
    fitted by ``hri robot shapes`` have ``end`` = ``link`` and both points in that
    link's frame.
    """

    link: str
    end: str
    radius: float = _f(0.05, Range(0.0, 1.0, open_lo=True), "m")
    offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0], metadata={
        "len": 3, "abs_max": 10.0, "doc": "first end, in link's frame (m)"})
    end_offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0], metadata={
        "len": 3, "abs_max": 10.0, "doc": "second end, in end's frame (m)"})


def _default_segments() -> dict[str, Segment]:
    segs = {
        "pedestal": Segment("base_link", "torso_link_b1", 0.20),
        "torso": Segment("torso_link_b1", "torso_link_top", 0.15),
    }
    radii = {"link_1_s": 0.09, "link_2_l": 0.08, "link_3_e": 0.08, "link_4_u": 0.07,
             "link_5_r": 0.07, "link_6_b": 0.06, "link_7_t": 0.05}
    ends = {"link_1_s": "link_2_l", "link_2_l": "link_3_e", "link_3_e": "link_4_u",
            "link_4_u": "link_5_r", "link_5_r": "link_6_b", "link_6_b": "link_7_t",
            "link_7_t": "tool_tip"}
    for arm in ("arm_left", "arm_right"):
        for link, r in radii.items():
            segs[f"{arm}_{link}"] = Segment(f"{arm}_{link}", f"{arm}_{ends[link]}", r)
    return segs


@dataclass(frozen=True)
class ChainConfig:
    """A serial chain from ``base`` link to ``tip`` link."""

    base: str
    tip: str


def _default_chains() -> dict[str, ChainConfig]:
    return {
        "arm_left": ChainConfig("base_link", "arm_left_link_tool0"),
        "arm_right": ChainConfig("base_link", "arm_right_link_tool0"),
    }


@dataclass(frozen=True)
class RobotConfig:
    """The robot model: URDF, chains, bounding segments."""

    urdf: str = field(default="", metadata={"doc": "URDF path; empty = bundled DIA10 stand-in"})
    controlled_chain: str = "arm_left"
    chains: dict[str, ChainConfig] = field(default_factory=_default_chains)
    segments: dict[str, Segment] = field(default_factory=_default_segments)
    target_link: str = "arm_left_target"
    target_radius: float = _f(0.04, Range(0.0, 1.0, open_lo=True),
                              "calibration target sphere radius (m)")


@dataclass(frozen=True)
class CameraConfig:
    """A pinhole camera: resolution and intrinsics (px)."""

    width: int = _f(320, Range(1, MAX_IMAGE_SIDE))
    height: int = _f(240, Range(1, MAX_IMAGE_SIDE))
    fx: float = _f(287.9, Range(0.0, 1e5, open_lo=True))
    fy: float = _f(287.9, Range(0.0, 1e5, open_lo=True))
    cx: float = _f(157.25, Range(0.0, MAX_IMAGE_SIDE), "principal point, within the image")
    cy: float = _f(117.75, Range(0.0, MAX_IMAGE_SIDE), "principal point, within the image")


def _rgb_default() -> CameraConfig:
    return CameraConfig(320, 240, 262.5, 262.5, 159.75, 119.75)


@dataclass(frozen=True)
class SensorConfig:
    """The Kinect (sensor spec): depth and RGB cameras, range, noise, placement."""

    depth: CameraConfig = field(default_factory=CameraConfig)
    rgb: CameraConfig = field(default_factory=_rgb_default)
    rate_hz: float = _f(30.0, Range(0.0, 1000.0, open_lo=True))
    min_range: float = _f(0.4, Range(0.0, 65.535, open_lo=True), "closer readings are 0 (m)")
    max_range: float = _f(4.0, Range(0.0, 65.535, open_lo=True),
                          "farther readings are 0 (m); ≤ 65.535, the uint16 mm range")
    noise_a: float = _f(0.0012, Range(0.0, 1.0), "σ_z = a + b (z − 0.4)² (m)")
    noise_b: float = _f(0.0019, Range(0.0, 1.0))
    disparity_step: float = _f(2.85e-3, Range(0.0, 1.0), "depth resolution k z² (m)")
    t_cd: list[float] = field(default_factory=lambda: [0.025, 0.0, 0.0],
                              metadata={"len": 3, "abs_max": 1.0,
                                        "doc": "RGB → depth offset (m)"})
    position: list[float] = field(default_factory=lambda: [2.25, 0.0, 0.96],
                                  metadata={"len": 3, "abs_max": 100.0,
                                            "doc": "camera in base frame (m)"})
    look_at: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.96],
                                 metadata={"len": 3, "abs_max": 100.0,
                                           "doc": "point the camera faces (m)"})


@dataclass(frozen=True)
class FilterConfig:
    """Robot removal (§4.3): method, shapes per link, padding, reach crop."""

    method: str = field(default="spheres",
                        metadata={"choices": ("spheres", "cylinders", "ellipsoids")})
    lam: int = field(default=5, metadata={"check": _positive, "doc": "shapes per link (λ); "
                                          f"λ × segments ≤ {MAX_SHAPES}"})
    padding: float = _f(0.0, Range(0.0, 1.0), "added to every link radius (m)")
    padding_per_link: dict[str, float] = field(default_factory=dict)
    reach_margin: float = _f(0.6, Range(0.0, 10.0), "keep points within this of the shapes (m)")
    voxel: float = _f(0.02, _voxel, "voxel size for downsampling (m); 0 = off")
    cylinder_caps: bool = field(default=True, metadata={
        "doc": "lengthen each cylinder by its radius at both ends (false: Algorithm II "
               "exactly as Observation 1 reads)"})
    workspace: bool = field(default=True, metadata={
        "doc": "drop points outside the robot's workspace ball first (§4.3.3)"})
    threads: int = field(default=1, metadata={"check": Range(1, 256),
                                               "doc": "threads of the filter kernels"})
    min_height: float = field(default=0.05, metadata={
        "check": Range(-10.0, 10.0),
        "doc": "obstacle points lower than this (the floor, m) are background"})
    neighbour_radius: float = _f(0.08, Range(0.0, 1.0, open_lo=True), "an obstacle point "
                                 "needs min_neighbours other kept points within this (m)")
    min_neighbours: int = field(default=3, metadata={
        "check": Range(0, 1000), "doc": "fewer neighbours: an isolated pixel, not an "
                                        "obstacle (0 = keep every point)"})


@dataclass(frozen=True)
class ControllerConfig:
    """The kinematic controller (§3.5 of the method spec)."""

    k_p: float = _f(50.0, _positive, "position gain K_p (1/s); K_p / rate_hz ≤ 1")
    k_o: float = _f(0.05, _positive, "orientation gain K_o (rad/s); K_o / rate_hz ≤ 1")
    k_lo: float = _f(0.05, Range(0.0, 1e3), "link repulsion gain k_LO")
    eta_lim: float = _f(0.6, Range(0.0, 10.0, open_lo=True),
                        "link influence distance, plus the link radius (m)")
    v_max: float = _f(0.35, Range(0.0, 10.0), "EE repulsion peak speed (m/s)")
    rho: float = _f(0.6, Range(0.0, 10.0, open_lo=True), "EE influence distance ρ (m)")
    b: float = _f(9.0, Range(0.0, 1e3, open_lo=True), "EE repulsion shape factor")
    fdot_r_max: float = _f(1.0, Range(0.0, 10.0, open_lo=True), "ḟ_r,max (m/s)")
    c: float = _f(9.0, Range(0.0, 1e3, open_lo=True), "direction-change shape factor")
    p0: list[float] = field(default_factory=lambda: [0.816, 0.656, 1.337],
                            metadata={"len": 3, "abs_max": 10.0,
                                      "doc": "initial EE position (m)"})
    rate_hz: float = _f(500.0, Range(0.0, 1e4, open_lo=True), "control loop rate (Hz)")
    task: str = field(default="pose", metadata={"choices": ("position", "pose")})
    obstacles: str = field(default="nearest", metadata={"choices": ("nearest", "sum")})
    min_manipulability: float = _f(1e-3, Range(0.0, 1.0), "stop below this w(θ)")
    damping: float = _f(0.0, Range(0.0, 10.0), "damped least squares factor; 0 = off")
    velocity_limit_scale: float = _f(1.0, Range(0.0, 1.0, open_lo=True),
                                     "fraction of the URDF velocity limits")
    near_limit_margin: float = _f(0.1, Range(0.0, 1.0),
                                  "half-range fraction that raises NEAR_JOINT_LIMIT")
    switch_hysteresis: float = _f(0.0, Range(0.0, 10.0), "tracking resumes at ρ + this (m)")


@dataclass(frozen=True)
class Config:
    """The effective configuration."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    filter: FilterConfig = field(default_factory=FilterConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict, as YAML would hold it."""
        return dataclasses.asdict(self)

    def digest(self) -> str:
        """SHA-256 of the canonical JSON of the configuration (for provenance)."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _build(tp: Any, value: Any, path: str, base: Any) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{path or 'config'}: expected a mapping, got {short(value)}",
                              path)
        hints = typing.get_type_hints(tp)
        names = {f.name: f for f in dataclasses.fields(tp)}
        unknown = sorted(set(value) - set(names))
        if unknown:
            where = f"{path}." if path else ""
            raise ConfigError(f"{where}{short(unknown[0])[1:-1][:60]}: unknown key "
                              f"(known: {', '.join(names)})", f"{where}{unknown[0]}")
        kwargs = {}
        for name, f in names.items():
            key = f"{path}.{name}" if path else name
            current = getattr(base, name) if base is not None else _default_of(f, key)
            if name in value:
                v = _build(hints[name], value[name], key, current)
                _check(f, v, key)
                kwargs[name] = v
            else:
                kwargs[name] = current
        return tp(**kwargs)
    if origin is dict:
        _, vtp = typing.get_args(tp)
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping, got {short(value)}", path)
        out = dict(base) if base else {}
        for k, v in value.items():
            out[str(k)] = _build(vtp, v, f"{path}.{k}", out.get(str(k)))
        return out
    if origin is list:
        (etp,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{path}: expected a list, got {short(value)}", path)
        return [_build(etp, v, f"{path}[{i}]", None) for i, v in enumerate(value)]
    if origin in (typing.Union, types.UnionType):
        raise ConfigError(f"{path}: unsupported type")  # pragma: no cover
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: expected a number, got {short(value)}", path)
        try:
            x = float(value)
        except OverflowError:
            x = math.inf
        if not math.isfinite(x):
            raise ConfigError(f"{path}: expected a finite number, got {short(value)}", path)
        return x
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {short(value)}", path)
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {short(value)}", path)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {short(value)}", path)
        if len(value) > 4096:
            raise ConfigError(f"{path}: string longer than 4096 characters", path)
        return value
    raise ConfigError(f"{path}: unsupported type {_type_name(tp)}")  # pragma: no cover


def _default_of(f: dataclasses.Field, key: str) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None  # required field: must be given


def _check(f: dataclasses.Field, v: Any, key: str) -> None:
    meta = f.metadata
    check = meta.get("check")
    if check is not None and not check(v):
        why = (str(check) if check.hi is not None else "") if isinstance(check, Range) \
            else (check.__doc__ or "")
        raise ConfigError(f"{key}: value {short(v)} out of range" + (f" ({why})" if why else ""),
                          key)
    if "choices" in meta and v not in meta["choices"]:
        raise ConfigError(f"{key}: {short(v)} is not one of {', '.join(meta['choices'])}", key)
    if "len" in meta and len(v) != meta["len"]:
        raise ConfigError(f"{key}: expected {meta['len']} values, got {len(v)}", key)
    bound = meta.get("abs_max")
    if bound is not None and any(abs(x) > bound for x in v):
        raise ConfigError(f"{key}: value {short(v)} out of range (|x| ≤ {bound:g})", key)


def from_dict(data: dict[str, Any] | None, base: Config | None = None) -> Config:
    """Merge ``data`` over ``base`` (default: the defaults) and validate."""
    base = profile_base(data, base if base is not None else Config())
    cfg = profile_defaults(_build(Config, data or {}, "", base))
    check_whole(cfg)
    return cfg


def load(path: str | Path | None = None) -> Config:
    """Load a YAML configuration file merged over the defaults; ``None`` = defaults."""
    from hri_tools import yaml_io

    if path is None:
        return Config()
    p = Path(path)
    try:
        data = yaml_io.load(p)
    except yaml_io.YamlError as exc:
        raise ConfigError(str(exc)) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: top level must be a mapping")
    try:
        return from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}", exc.key) from None


def to_yaml(cfg: Config) -> str:
    """The configuration as YAML text (keys in schema order)."""
    import yaml

    return yaml.safe_dump(cfg.to_dict(), sort_keys=False)
