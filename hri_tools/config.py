"""The one configuration schema: robot, sensor, filter and controller parameters.

Defaults are the dissertation's values (method spec §3.5, §5, §7) and the
stand-in's choices. A user YAML file is merged over the defaults key by key;
unknown keys, wrong types, non-finite numbers (``.inf``, ``.nan``) and
out-of-range values raise :class:`ConfigError` naming the dotted key
(``controller.k_p``) and the range; sizes are capped (:data:`MAX_SHAPES`,
:data:`MAX_IMAGE_SIDE`). The file is read by :mod:`hri_tools.yaml_io` (no
aliases, bounded depth, UTF-8). The generic machinery (ranges, building and
checking a section) is :mod:`hri_tools.config_schema`; the rules across keys are
:mod:`hri_tools.config_rules`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

# re-exported (their home is config_rules): MAX_SHAPES, ConfigError, check_lam
from hri_tools.config_rules import MAX_SHAPES as MAX_SHAPES
from hri_tools.config_rules import ConfigError as ConfigError
from hri_tools.config_rules import check_lam as check_lam
from hri_tools.config_rules import check_whole, profile_base, profile_defaults

# re-exported (its home is config_schema): Range, MIN_VOXEL
from hri_tools.config_schema import MIN_VOXEL as MIN_VOXEL
from hri_tools.config_schema import POSITIVE
from hri_tools.config_schema import Range as Range
from hri_tools.config_schema import build as _build
from hri_tools.config_schema import num as _f
from hri_tools.config_schema import topic as _topic
from hri_tools.config_schema import topic_or_sibling as _topic_or_sibling
from hri_tools.config_schema import voxel as _voxel
from hri_tools.logs import schemas as _sch

__all__ = ["CameraConfig", "ChainConfig", "CircleConfig", "Config", "ControllerConfig",
           "FilterConfig", "Range", "RobotConfig", "Segment", "SensorConfig", "TaskConfig",
           "TopicsConfig", "from_dict", "load", "to_yaml"]

#: Largest camera width or height (px).
MAX_IMAGE_SIDE = 4096


@dataclass(frozen=True)
class Segment:
    """A bounding segment for filters and avoidance.

    From the point ``offset`` of ``link``'s frame to the point ``end_offset`` of
    ``end``'s frame (both default to the frame origins, which lie on joint axes, so
    the segment is rigid with ``link``), with ``radius`` (m) around the axis. Shapes
    fitted by ``hri robot shapes`` have ``end`` = ``link`` and both points in that
    link's frame and ``fitted`` set: their ends lie on the geometry, not on joint axes.
    """

    link: str
    end: str
    radius: float = _f(0.05, Range(0.0, 1.0, open_lo=True), "m")
    offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0], metadata={
        "len": 3, "abs_max": 10.0, "doc": "first end, in link's frame (m)"})
    end_offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0], metadata={
        "len": 3, "abs_max": 10.0, "doc": "second end, in end's frame (m)"})
    fitted: bool = field(default=False, metadata={
        "doc": "the cylinder holds the link's geometry end to end (hri robot shapes): "
               "spheres are centred inside it and cylinders get no caps"})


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
    lam: int = field(default=5, metadata={"check": POSITIVE, "doc": "shapes per link (λ); "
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

    k_p: float = _f(50.0, POSITIVE, "position gain K_p (1/s); K_p / rate_hz ≤ 1")
    k_o: float = _f(0.05, POSITIVE, "orientation gain K_o (rad/s); K_o / rate_hz ≤ 1")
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
class CircleConfig:
    """A circle task (§4 of the method spec) in the base frame."""

    center: list[float] = field(default_factory=list, metadata={"doc": "(m), 3 values"})
    radius: float = _f(0.1, Range(0.0, 5.0, open_lo=True), "m")
    normal: list[float] = field(default_factory=lambda: [1.0, 0.0, 0.0],
                                metadata={"doc": "plane normal, 3 values, not zero"})
    period: float = _f(10.0, Range(0.0, 1e4, open_lo=True), "s per turn")


@dataclass(frozen=True)
class TaskConfig:
    """The replayed task when neither ``--task`` nor the log gives one (``type`` empty:
    the regulation at the start pose); points in the base frame (m)."""

    type: str = field(default="", metadata={"choices": ("", "regulation", "waypoints",
                                                        "circle")})
    control: str = field(default="", metadata={
        "choices": ("", "pose", "position"),
        "doc": "empty: the type's (position for waypoints, else pose)"})
    avoidance: list[str] = field(default_factory=lambda: ["links", "ee"],
                                 metadata={"doc": "repulsive fields: links, ee"})
    waypoints: list[list[float]] = field(default_factory=list, metadata={"doc": "(m)"})
    tolerance: float = _f(0.005, Range(0.0, 1.0, open_lo=True), "waypoint reached (m)")
    hold: float = _f(0.0, Range(0.0, 1e4), "wait at each waypoint (s)")
    switch_on_obstacle: bool = field(default=False, metadata={
        "doc": "the §3.4 switch: regulate while an obstacle is within ρ"})
    circle: CircleConfig = field(default_factory=CircleConfig)


@dataclass(frozen=True)
class TopicsConfig:
    """Where frames come from in a log (docs/frames.md); options override each key."""

    depth: str = field(default=_sch.DEPTH_TOPIC, metadata={"check": _topic})
    depth_info: str = field(default="", metadata={"check": _topic_or_sibling})
    joints: str = field(default=_sch.JOINT_STATES_TOPIC, metadata={"check": _topic})
    rgb: str = field(default=_sch.RGB_TOPIC, metadata={"check": _topic})
    rgb_info: str = field(default="", metadata={"check": _topic_or_sibling})
    depth_scale: float = _f(0.0, Range(0.0, 1.0), "m per 16UC1 unit; 0 = 0.001 (mm)")


@dataclass(frozen=True)
class Config:
    """The effective configuration."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    filter: FilterConfig = field(default_factory=FilterConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    topics: TopicsConfig = field(default_factory=TopicsConfig)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict, as YAML would hold it."""
        return dataclasses.asdict(self)

    def digest(self) -> str:
        """SHA-256 of the canonical JSON of the configuration (for provenance)."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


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
