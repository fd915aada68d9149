"""Configuration rules across keys (the URDF profile, named segments and chains, ordered
ranges, the λ cap) and the configuration's error class; :mod:`hri_tools.config` builds
the schema and calls these after merging a file over the defaults."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

from hri_tools.errors import InputError, short

if TYPE_CHECKING:
    from hri_tools.config import Config

#: Largest λ × bounding segments: the filters allocate shapes × points per frame.
MAX_SHAPES = 5000


class ConfigError(InputError):
    """A configuration file or value is invalid (``.key``: the dotted key, when known)."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


def profile_base(data: Any, base: Config) -> Config:
    """When ``data`` sets ``robot.urdf`` to another robot than ``base``'s, that robot's
    chains, segments, controlled chain and target come from ``data`` alone: nothing of
    the bundled stand-in's is merged in."""
    robot = data.get("robot") if isinstance(data, dict) else None
    urdf = robot.get("urdf") if isinstance(robot, dict) else None
    if not isinstance(urdf, str) or not urdf or urdf == base.robot.urdf:
        return base
    return dataclasses.replace(base, robot=dataclasses.replace(
        base.robot, chains={}, segments={}, controlled_chain="", target_link=""))


#: ``robot.urdf: pybullet_data:franka_panda/panda.urdf`` is a file of the installed
#: ``pybullet_data`` package (a profile that works on any machine).
PYBULLET_DATA_PREFIX = "pybullet_data:"


def expand_urdf(urdf: str) -> str:
    """``robot.urdf`` with a ``pybullet_data:`` prefix replaced by the installed
    package's folder (an absolute path); any other value as it is."""
    if not urdf.startswith(PYBULLET_DATA_PREFIX):
        return urdf
    rel = urdf[len(PYBULLET_DATA_PREFIX):].lstrip("/")
    try:
        import pybullet_data
    except ImportError:
        raise ConfigError(f"robot.urdf: {short(urdf)} needs the pybullet_data package "
                          "(pip install pybullet)", "robot.urdf") from None
    from pathlib import Path

    return str(Path(pybullet_data.getDataPath()).resolve() / rel)


def profile_defaults(cfg: Config) -> Config:
    """A URDF profile's unset controlled chain is its only chain; its unset target link
    is the controlled chain's tip; a ``pybullet_data:`` URDF is expanded
    (:func:`expand_urdf`)."""
    r = cfg.robot
    if not r.urdf:
        return cfg
    r = dataclasses.replace(r, urdf=expand_urdf(r.urdf))
    if not r.chains:
        raise ConfigError(f"robot.chains: none given for robot.urdf {short(r.urdf)} (`hri robot "
                          "shapes URDF -o robot.yaml` writes a profile)", "robot.chains")
    chain = r.controlled_chain or (next(iter(r.chains)) if len(r.chains) == 1 else "")
    target = r.target_link or (r.chains[chain].tip if chain in r.chains else "")
    return dataclasses.replace(cfg, robot=dataclasses.replace(
        r, controlled_chain=chain, target_link=target))


def check_lam(lam: int, segments: int, key: str = "filter.lam") -> None:
    """Refuse λ × ``segments`` above :data:`MAX_SHAPES` (the filters' memory grows with it)."""
    if lam < 1 or lam * max(segments, 1) > MAX_SHAPES:
        raise ConfigError(f"{key}: λ = {lam} × {segments} segments exceeds the cap of "
                          f"{MAX_SHAPES} shapes (MAX_SHAPES)" if lam >= 1 else
                          f"{key}: λ = {lam} must be ≥ 1", key)


def _point(v: list[float], key: str, *, nonzero: bool = False) -> None:
    """A point or direction of the task: 3 values within ±10 m (a direction not zero)."""
    if len(v) != 3:
        raise ConfigError(f"{key}: expected 3 values, got {len(v)}", key)
    if any(abs(x) > 10.0 for x in v):
        raise ConfigError(f"{key}: value {short(v)} out of range (|x| ≤ 10 m)", key)
    if nonzero and not any(v):
        raise ConfigError(f"{key}: must not be zero", key)


def check_task(cfg: Config) -> None:
    """The ``task`` section: a waypoint list for waypoints, a circle for a circle, known
    avoidance terms, and no description of another type than ``task.type``."""
    t = cfg.task
    for i, term in enumerate(t.avoidance):
        if term not in ("links", "ee") or term in t.avoidance[:i]:
            raise ConfigError(f"task.avoidance[{i}]: {short(term)} is not links or ee (each "
                              "once)", f"task.avoidance[{i}]")
    if t.waypoints and t.type != "waypoints":
        raise ConfigError(f"task.waypoints: given, but task.type is {short(t.type)}, not "
                          "waypoints", "task.waypoints")
    if t.circle.center and t.type != "circle":
        raise ConfigError(f"task.circle: given, but task.type is {short(t.type)}, not circle",
                          "task.circle")
    if t.type == "waypoints":
        if not t.waypoints:
            raise ConfigError("task.waypoints: task.type waypoints needs at least one point "
                              "[x, y, z] (m, base frame)", "task.waypoints")
        for i, w in enumerate(t.waypoints):
            _point(w, f"task.waypoints[{i}]")
    if t.type == "circle":
        if not t.circle.center:
            raise ConfigError("task.circle.center: task.type circle needs a center [x, y, z] "
                              "(m, base frame)", "task.circle.center")
        _point(t.circle.center, "task.circle.center")
        _point(t.circle.normal, "task.circle.normal", nonzero=True)


def check_whole(cfg: Config) -> None:
    """Rules across keys: segments named, chains known, ranges ordered, caps, the task."""
    check_task(cfg)
    r = cfg.robot
    for name, seg in r.segments.items():
        if not seg.link or not seg.end:
            raise ConfigError(f"robot.segments.{name}: needs both 'link' and 'end'",
                              f"robot.segments.{name}")
    for name, ch in r.chains.items():
        if not ch.base or not ch.tip:
            raise ConfigError(f"robot.chains.{name}: needs both 'base' and 'tip'",
                              f"robot.chains.{name}")
    if r.controlled_chain not in r.chains:
        raise ConfigError(f"robot.controlled_chain: unknown chain {short(r.controlled_chain)} "
                          f"(known: {', '.join(r.chains) or 'none'})", "robot.controlled_chain")
    for name, pad in cfg.filter.padding_per_link.items():
        if not 0 <= pad <= 1.0:
            raise ConfigError(f"filter.padding_per_link.{name}: value {short(pad)} out of "
                              "range (must be ≥ 0 and ≤ 1)", f"filter.padding_per_link.{name}")
    check_lam(cfg.filter.lam, len(r.segments))
    s = cfg.sensor
    if not s.min_range < s.max_range:
        raise ConfigError(f"sensor.min_range: {s.min_range:g} m must be below sensor.max_range "
                          f"({s.max_range:g} m)", "sensor.min_range")
    for cam_name in ("depth", "rgb"):
        cam = getattr(s, cam_name)
        for axis, size in (("cx", cam.width), ("cy", cam.height)):
            v = getattr(cam, axis)
            if not 0 <= v <= size:
                key = f"sensor.{cam_name}.{axis}"
                raise ConfigError(f"{key}: value {v:g} px out of range (must lie in the image, "
                                  f"0 .. {size})", key)
    c = cfg.controller
    for gain in ("k_p", "k_o"):
        if getattr(c, gain) > c.rate_hz:
            key = f"controller.{gain}"
            raise ConfigError(f"{key}: value {getattr(c, gain):g} out of range ({gain} / "
                              f"controller.rate_hz = {getattr(c, gain) / c.rate_hz:.3g} "
                              "must be ≤ 1: the discrete loop would overshoot)", key)
    check_topics(cfg)


def check_topics(cfg: Config) -> None:
    """The ``topics:`` section names different topics for the depth and RGB images and
    their camera_info (an image topic is not a CameraInfo topic)."""
    t = cfg.topics
    images = {t.depth: "topics.depth", t.rgb: "topics.rgb"}
    if t.depth == t.rgb:
        raise ConfigError(f"topics.rgb: {short(t.rgb)} is also topics.depth", "topics.rgb")
    for key, value in (("topics.depth_info", t.depth_info), ("topics.rgb_info", t.rgb_info)):
        if value in images:
            raise ConfigError(f"{key}: {short(value)} is the image topic {images[value]}, not "
                              "a camera_info topic", key)
