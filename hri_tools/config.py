"""The one configuration schema: robot, sensor, filter and controller parameters.

Defaults are the dissertation's values (method spec §3.5, §5, §7) and the
stand-in's choices. A user YAML file is merged over the defaults key by key;
unknown keys, wrong types and out-of-range values raise :class:`ConfigError`
naming the dotted key (``controller.k_p``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from hri_tools.errors import InputError


class ConfigError(InputError):
    """A configuration file or value is invalid."""


def _positive(v: float) -> bool:
    return v > 0


def _non_negative(v: float) -> bool:
    return v >= 0


def _f(default: float, check: Any = None, doc: str = "") -> Any:
    return field(default=default, metadata={"check": check, "doc": doc})


@dataclass(frozen=True)
class Segment:
    """A bounding segment for filters and avoidance.

    From the origin of ``link``'s frame to the origin of ``end``'s frame, with
    ``radius`` (m) around the axis. Both origins lie on joint axes, so the
    segment is rigid with ``link``.
    """

    link: str
    end: str
    radius: float = _f(0.05, _positive)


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
    target_radius: float = _f(0.04, _positive, "calibration target sphere radius (m)")


@dataclass(frozen=True)
class CameraConfig:
    """A pinhole camera: resolution and intrinsics (px)."""

    width: int = 320
    height: int = 240
    fx: float = _f(287.9, _positive)
    fy: float = _f(287.9, _positive)
    cx: float = 157.25
    cy: float = 117.75


def _rgb_default() -> CameraConfig:
    return CameraConfig(320, 240, 262.5, 262.5, 159.75, 119.75)


@dataclass(frozen=True)
class SensorConfig:
    """The Kinect (sensor spec): depth and RGB cameras, range, noise, placement."""

    depth: CameraConfig = field(default_factory=CameraConfig)
    rgb: CameraConfig = field(default_factory=_rgb_default)
    rate_hz: float = _f(30.0, _positive)
    min_range: float = _f(0.4, _positive, "closer readings are 0 (m)")
    max_range: float = _f(4.0, _positive, "farther readings are 0 (m)")
    noise_a: float = _f(0.0012, _non_negative, "σ_z = a + b (z − 0.4)² (m)")
    noise_b: float = _f(0.0019, _non_negative)
    disparity_step: float = _f(2.85e-3, _non_negative, "depth resolution k z² (m)")
    t_cd: list[float] = field(default_factory=lambda: [0.025, 0.0, 0.0],
                              metadata={"len": 3, "doc": "RGB → depth offset (m)"})
    position: list[float] = field(default_factory=lambda: [2.25, 0.0, 0.96],
                                  metadata={"len": 3, "doc": "camera in base frame (m)"})
    look_at: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.96],
                                 metadata={"len": 3, "doc": "point the camera faces (m)"})


@dataclass(frozen=True)
class FilterConfig:
    """Robot removal (§4.3): method, shapes per link, padding, reach crop."""

    method: str = field(default="spheres",
                        metadata={"choices": ("spheres", "cylinders", "ellipsoids")})
    lam: int = field(default=5, metadata={"check": _positive, "doc": "shapes per link (λ)"})
    padding: float = _f(0.0, _non_negative, "added to every link radius (m)")
    padding_per_link: dict[str, float] = field(default_factory=dict)
    reach_margin: float = _f(0.6, _non_negative, "keep points within this of the shapes (m)")
    voxel: float = _f(0.02, _non_negative, "voxel size for downsampling (m); 0 = off")
    cylinder_caps: bool = field(default=True, metadata={
        "doc": "lengthen each cylinder by its radius at both ends (false: Algorithm II "
               "exactly as Observation 1 reads)"})
    workspace: bool = field(default=True, metadata={
        "doc": "drop points outside the robot's workspace ball first (§4.3.3)"})
    threads: int = field(default=1, metadata={"check": _positive,
                                               "doc": "threads of the filter kernels"})
    min_height: float = field(default=0.05, metadata={
        "doc": "obstacle points lower than this (the floor, m) are background"})


@dataclass(frozen=True)
class ControllerConfig:
    """The kinematic controller (§3.5 of the method spec)."""

    k_p: float = _f(50.0, _positive, "position gain K_p (1/s)")
    k_o: float = _f(0.05, _positive, "orientation gain K_o (rad/s)")
    k_lo: float = _f(0.05, _non_negative, "link repulsion gain k_LO")
    eta_lim: float = _f(0.6, _positive, "link influence distance, plus the link radius (m)")
    v_max: float = _f(0.35, _non_negative, "EE repulsion peak speed (m/s)")
    rho: float = _f(0.6, _positive, "EE influence distance ρ (m)")
    b: float = _f(9.0, _positive, "EE repulsion shape factor")
    fdot_r_max: float = _f(1.0, _positive, "ḟ_r,max (m/s)")
    c: float = _f(9.0, _positive, "direction-change shape factor")
    p0: list[float] = field(default_factory=lambda: [0.816, 0.656, 1.337],
                            metadata={"len": 3, "doc": "initial EE position (m)"})
    rate_hz: float = _f(500.0, _positive, "control loop rate")
    task: str = field(default="pose", metadata={"choices": ("position", "pose")})
    obstacles: str = field(default="nearest", metadata={"choices": ("nearest", "sum")})
    min_manipulability: float = _f(1e-3, _non_negative, "stop below this w(θ)")
    damping: float = _f(0.0, _non_negative, "damped least squares factor; 0 = off")
    velocity_limit_scale: float = _f(1.0, _positive, "fraction of the URDF velocity limits")
    near_limit_margin: float = _f(0.1, _non_negative,
                                  "half-range fraction that raises NEAR_JOINT_LIMIT")
    switch_hysteresis: float = _f(0.0, _non_negative, "tracking resumes at ρ + this (m)")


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
            raise ConfigError(f"{path or 'config'}: expected a mapping, got {value!r}")
        hints = typing.get_type_hints(tp)
        names = {f.name: f for f in dataclasses.fields(tp)}
        unknown = sorted(set(value) - set(names))
        if unknown:
            where = f"{path}." if path else ""
            raise ConfigError(f"{where}{unknown[0]}: unknown key (known: {', '.join(names)})")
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
            raise ConfigError(f"{path}: expected a mapping, got {value!r}")
        out = dict(base) if base else {}
        for k, v in value.items():
            out[str(k)] = _build(vtp, v, f"{path}.{k}", out.get(str(k)))
        return out
    if origin is list:
        (etp,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{path}: expected a list, got {value!r}")
        return [_build(etp, v, f"{path}[{i}]", None) for i, v in enumerate(value)]
    if origin in (typing.Union, types.UnionType):
        raise ConfigError(f"{path}: unsupported type")  # pragma: no cover
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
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
        raise ConfigError(f"{key}: value {v!r} out of range")
    if "choices" in meta and v not in meta["choices"]:
        raise ConfigError(f"{key}: {v!r} is not one of {', '.join(meta['choices'])}")
    if "len" in meta and len(v) != meta["len"]:
        raise ConfigError(f"{key}: expected {meta['len']} values, got {len(v)}")


def from_dict(data: dict[str, Any] | None, base: Config | None = None) -> Config:
    """Merge ``data`` over ``base`` (default: the defaults) and validate."""
    base = base if base is not None else Config()
    cfg = _build(Config, data or {}, "", base)
    for name, seg in cfg.robot.segments.items():
        if not seg.link or not seg.end:
            raise ConfigError(f"robot.segments.{name}: needs both 'link' and 'end'")
    for name, pad in cfg.filter.padding_per_link.items():
        if pad < 0:
            raise ConfigError(f"filter.padding_per_link.{name}: value {pad!r} out of range")
    return cfg


def load(path: str | Path | None = None) -> Config:
    """Load a YAML configuration file merged over the defaults; ``None`` = defaults."""
    if path is None:
        return Config()
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read: {exc.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise ConfigError(f"{p}: not valid YAML{where}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: top level must be a mapping")
    try:
        return from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None


def to_yaml(cfg: Config) -> str:
    """The configuration as YAML text (keys in schema order)."""
    return yaml.safe_dump(cfg.to_dict(), sort_keys=False)
