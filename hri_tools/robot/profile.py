"""Robot profiles: the ``robot:`` configuration of a URDF (chains, target, segments).

With ``robot.urdf`` set, a configuration's chains, segments, controlled chain and
target come from that robot's profile only (nothing of the bundled stand-in is
merged in, :mod:`hri_tools.config`). :func:`profile_yaml` writes the profile that
``hri robot shapes`` fits (``hri config check`` checks a profile against its URDF).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hri_tools.robot.errors import RobotError
from hri_tools.robot.shape_fit import RobotFit
from hri_tools.robot.urdf import RobotDescription

REVOLUTE = ("revolute", "continuous")


def main_chain(desc: RobotDescription) -> tuple[str, str]:
    """(base, tip) of the arm: from the root to the link reached through the most
    revolute joints, then the fewest prismatic ones (fingers), then the most fixed
    ones (a tool frame); ties go to the link first in the file."""
    children = {j.child for j in desc.joints}
    roots = [ln for ln in desc.links if ln not in children]
    if len(roots) != 1:
        raise RobotError(f"{desc.source}: expected one root link, found {roots}")
    parent = {j.child: j for j in desc.joints}
    best: tuple[int, int, int] | None = None
    tip = roots[0]
    for link in desc.links:
        rev = pri = fix = 0
        at = link
        while at in parent:
            j = parent[at]
            rev += j.type in REVOLUTE
            pri += j.type == "prismatic"
            fix += j.type == "fixed"
            at = j.parent
        score = (rev, -pri, fix)
        if best is None or score > best:
            best, tip = score, link
    if best is None or best[0] == 0:
        raise RobotError(f"{desc.source}: no revolute joint, no arm chain")
    return roots[0], tip


def _point(v: np.ndarray) -> list[float]:
    return [round(float(x), 6) + 0.0 for x in v]


def profile_dict(fit: RobotFit, desc: RobotDescription) -> dict[str, Any]:
    """The ``robot:`` section for ``fit``: the URDF's absolute path, one chain ``arm``
    (:func:`main_chain`), its tip as target, and one segment per fitted cylinder
    (``end`` = ``link``, both points in the link's frame, m; ``fitted``: its ends lie
    on the geometry)."""
    base, tip = main_chain(desc)
    segments: dict[str, Any] = {}
    for lf in fit.links:
        for name, c in zip(fit.segment_names(lf), lf.cylinders, strict=True):
            segments[name] = {"link": lf.link, "end": lf.link,
                              "radius": round(float(c.radius), 6),
                              "offset": _point(c.a), "end_offset": _point(c.b),
                              "fitted": True}
    return {"urdf": str(Path(fit.urdf).resolve()), "controlled_chain": "arm",
            "chains": {"arm": {"base": base, "tip": tip}}, "target_link": tip,
            "segments": segments}


def profile_yaml(fit: RobotFit, desc: RobotDescription, command: str = "") -> str:
    """The profile as YAML text (a configuration file of its own: ``--config`` it,
    or copy its ``robot:`` section), with a header naming the fit."""
    import yaml

    head = [f"# robot profile of {Path(fit.urdf).name}, written by `{command}`" if command
            else f"# robot profile of {Path(fit.urdf).name}",
            f"# cylinders fitted to the link geometry (padding {fit.padding:g} m, "
            f"seed {fit.seed}); per link:"]
    for lf in fit.links:
        ratio = "n/a (flat)" if lf.volume_ratio is None else f"{lf.volume_ratio:.2f}"
        head.append(f"#   {lf.link}: {len(lf.cylinders)} segment(s), coverage "
                    f"{100 * lf.coverage:.2f} %, volume ratio {ratio}")
    body = yaml.safe_dump({"robot": profile_dict(fit, desc)}, sort_keys=False,
                          default_flow_style=None, width=100)
    return "\n".join(head) + "\n" + body


def checked_profile_yaml(fit: RobotFit, desc: RobotDescription, command: str = "") -> str:
    """:func:`profile_yaml`, after the configuration loader has accepted it (its ranges,
    e.g. radius ≤ 1 m) and the robot model has been built from it (its links and
    chain against the URDF); :class:`RobotError` naming the URDF and the refused field
    otherwise, so that no unusable profile is written."""
    from hri_tools import config
    from hri_tools.robot.model import load_robot

    try:
        load_robot(config.from_dict({"robot": profile_dict(fit, desc)}).robot)
    except (config.ConfigError, RobotError) as exc:
        raise RobotError(f"{fit.urdf}: the fitted profile is not a valid configuration: "
                         f"{exc}") from None
    return profile_yaml(fit, desc, command)
