"""A small URDF reader: links, joints, origins, axes and limits (no meshes)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hri_tools.geometry.transforms import homogeneous, rpy_to_matrix
from hri_tools.robot.errors import RobotError

MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Joint:
    """A URDF joint. ``origin`` is the child frame in the parent frame at q = 0."""

    name: str
    type: str
    parent: str
    child: str
    origin: NDArray[np.float64]
    axis: NDArray[np.float64]
    lower: float
    upper: float
    velocity: float

    @property
    def movable(self) -> bool:
        """True for revolute, continuous and prismatic joints."""
        return self.type in MOVABLE


@dataclass(frozen=True)
class RobotDescription:
    """Links and joints of a URDF, in file order."""

    name: str
    links: tuple[str, ...]
    joints: tuple[Joint, ...]
    source: str


def floats(text: str | None, n: int, what: str, default: float = 0.0) -> NDArray[np.float64]:
    """The ``n`` finite numbers of an attribute's ``text`` (``default`` each when the
    attribute is absent); :class:`RobotError` naming ``what`` otherwise."""
    if text is None:
        return np.full(n, default)
    try:
        vals = np.array([float(x) for x in text.split()])
    except ValueError:
        raise RobotError(f"{what}: not {n} numbers: {text!r}") from None
    if vals.shape != (n,) or not np.all(np.isfinite(vals)):
        raise RobotError(f"{what}: expected {n} finite numbers, got {text!r}")
    return vals


def urdf_root(text: str, source: str) -> ET.Element:
    """The ``<robot>`` element of URDF text; :class:`RobotError` naming ``source``."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotError(f"{source}: not valid XML: {exc}") from None
    if root.tag != "robot":
        raise RobotError(f"{source}: top element is <{root.tag}>, expected <robot>")
    return root


def read_urdf_text(path: str | Path) -> str:
    """A URDF file's text; :class:`RobotError` naming the file when it cannot be read."""
    p = Path(path)
    try:
        return p.read_text()
    except OSError as exc:
        raise RobotError(f"{p}: cannot read URDF: {exc.strerror}") from None


def parse_urdf(text: str, source: str = "<string>") -> RobotDescription:
    """Parse URDF text into a :class:`RobotDescription`."""
    root = urdf_root(text, source)
    links = tuple(el.get("name", "") for el in root.findall("link"))
    if len(set(links)) != len(links) or "" in links:
        raise RobotError(f"{source}: link names must be unique and non-empty")
    joints = []
    for el in root.findall("joint"):
        name = el.get("name", "")
        kind = el.get("type", "")
        where = f"{source}: joint {name!r}"
        if kind not in (*MOVABLE, "fixed"):
            raise RobotError(f"{where}: unsupported type {kind!r}")
        parent = el.find("parent")
        child = el.find("child")
        if parent is None or child is None:
            raise RobotError(f"{where}: needs <parent> and <child>")
        origin_el = el.find("origin")
        xyz = floats(origin_el.get("xyz") if origin_el is not None else None, 3, f"{where} xyz")
        rpy = floats(origin_el.get("rpy") if origin_el is not None else None, 3, f"{where} rpy")
        axis_el = el.find("axis")
        axis = floats(axis_el.get("xyz") if axis_el is not None else None, 3, f"{where} axis")
        if axis_el is None:
            axis = np.array([1.0, 0.0, 0.0])
        lower, upper, velocity = -np.inf, np.inf, np.inf
        if kind in MOVABLE:
            norm = np.linalg.norm(axis)
            if norm == 0:
                raise RobotError(f"{where}: zero axis")
            axis = axis / norm
            lim = el.find("limit")
            if kind != "continuous":
                if lim is None:
                    raise RobotError(f"{where}: needs <limit>")
                lower = float(lim.get("lower", "0"))
                upper = float(lim.get("upper", "0"))
            if lim is not None and lim.get("velocity") is not None:
                velocity = float(lim.get("velocity", "inf"))
        joints.append(Joint(name, kind, parent.get("link", ""), child.get("link", ""),
                            homogeneous(rpy_to_matrix(rpy), xyz), axis, lower, upper, velocity))
    known = set(links)
    for j in joints:
        for end in (j.parent, j.child):
            if end not in known:
                raise RobotError(f"{source}: joint {j.name!r} names unknown link {end!r}")
    return RobotDescription(root.get("name", ""), links, tuple(joints), source)


def load_urdf(path: str | Path) -> RobotDescription:
    """Read and parse a URDF file."""
    return parse_urdf(read_urdf_text(path), str(Path(path)))
