"""Logs of the pybullet_data arms for docs/own-robot.md: profile, obstacle, log per robot.

Usage: .venv/bin/python scripts/own_robot_logs.py DIR [--robots panda,iiwa,xarm6]
       [--noise] [--seed N] [--force]

Per robot, into DIR: ``ROBOT.yaml``, the profile that ``hri robot shapes URDF -o``
writes (defaults); ``ROBOT.mcap``, 2 s of the robot held at a random configuration
(seeded; joints within their limits and ±2 rad) with a sphere of radius 0.08 m held
3-5 cm from the robot's true geometry near the tool (pybullet's closest points to
its collision shapes: :func:`hri_tools.sim.placement.place_sphere`, as
``tests/robot/test_robot_shape_filter.py`` places its obstacle), seen
by the Kinect (320 × 240, 15 Hz, exact depth to the mm or ``--noise``) from 1.6 m,
recorded by :func:`hri_tools.sim.urdf_log.record_urdf_log`. Then:

    .venv/bin/hri filter DIR/panda.mcap --config DIR/panda.yaml --compare

It prints one line per robot: the files, the configuration and the gap found. The
same arguments give the same bytes.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from hri_tools import config as cfg
from hri_tools.geometry.transforms import invert
from hri_tools.robot import load_robot, load_urdf
from hri_tools.robot.profile import checked_profile_yaml
from hri_tools.robot.shape_fit import fit_robot
from hri_tools.sim.placement import load_bullet_robot, place_sphere, random_configuration
from hri_tools.sim.urdf_log import (
    CameraSpec,
    SphereObstacle,
    UrdfLogError,
    record_urdf_log,
)

ROBOTS = {"panda": "franka_panda/panda.urdf", "iiwa": "kuka_iiwa/model.urdf",
          "xarm6": "xarm/xarm6_robot.urdf"}
RADIUS = 0.08  # obstacle sphere (m)
GAP = (0.03, 0.05)  # wanted distance from its surface to the robot's collision geometry (m)


class ScriptError(Exception):
    """Bad input or no place for the obstacle: one line on stderr, exit 2."""


def place_obstacle(urdf: str, model, q: np.ndarray, target_link: str) -> tuple[np.ndarray, float]:
    """Centre (base frame, m) of a sphere of :data:`RADIUS` placed :data:`GAP` from
    the robot at ``q`` by :func:`hri_tools.sim.placement.place_sphere`, moved out from
    the ``target_link`` origin, and that gap (m)."""
    robot = load_bullet_robot(urdf, model, q)
    try:
        T_wt = robot.frame(target_link)
        T_wr = T_wt @ invert(model.link_poses(q)[target_link])
        try:
            placed = place_sphere(robot, start_w=T_wt[:3, 3], radius=RADIUS, gap=GAP)
        except UrdfLogError as exc:
            raise ScriptError(f"{urdf}: {exc}") from None
    finally:
        robot.close()
    return (invert(T_wr) @ np.append(placed.centre_w, 1.0))[:3], placed.gap_m


def make(name: str, out: Path, *, noise: bool, seed: int, force: bool) -> str:
    """Profile and log of one robot in ``out``; a line saying what was made."""
    import pybullet_data

    urdf = os.path.join(pybullet_data.getDataPath(), ROBOTS[name])
    yaml_path, log_path = out / f"{name}.yaml", out / f"{name}.mcap"
    for p in (yaml_path, log_path):
        if p.exists() and not force:
            raise ScriptError(f"{p} exists (--force replaces it)")
    desc = load_urdf(urdf)
    text = checked_profile_yaml(fit_robot(urdf), desc,
                                f"hri robot shapes {ROBOTS[name]} -o {name}.yaml")
    tmp = yaml_path.with_name(yaml_path.name + ".partial")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(yaml_path)
    c = cfg.load(yaml_path)
    model = load_robot(c.robot)
    q = random_configuration(model, seed=seed, bound=2.0)
    centre, gap = place_obstacle(urdf, model, q, c.robot.target_link)
    ang = 0.4
    camera = CameraSpec(position=(1.6 * np.cos(ang), 1.6 * np.sin(ang), 0.9),
                        look_at=(0.0, 0.0, 0.4), resolution=(320, 240), rate_hz=15.0,
                        noise=noise)
    tmp = log_path.with_name(log_path.name + ".partial.mcap")
    res = record_urdf_log(c, tmp, q=q, camera=camera, duration_s=2.0, rate_hz=100.0,
                          seed=seed, obstacles=[SphereObstacle(
                              tuple(float(v) for v in centre), radius=RADIUS, name="ball")])
    tmp.replace(log_path)
    return (f"{name}: {yaml_path} {log_path} ({res.frames} frames), q = "
            f"[{', '.join(f'{v:.3f}' for v in q)}], obstacle gap {100 * gap:.1f} cm")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", type=Path, help="folder for ROBOT.yaml and ROBOT.mcap")
    ap.add_argument("--robots", default=",".join(ROBOTS),
                    help=f"comma-separated, of {', '.join(ROBOTS)}")
    ap.add_argument("--noise", action="store_true", help="the Kinect's depth noise")
    ap.add_argument("--seed", type=int, default=3, help="configuration and noise seed")
    ap.add_argument("--force", action="store_true", help="replace existing files")
    args = ap.parse_args(argv)
    names = args.robots.split(",")
    unknown = [n for n in names if n not in ROBOTS]
    if unknown:
        print(f"own_robot_logs: unknown robot {unknown[0]!r} (robots: {', '.join(ROBOTS)})",
              file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        for n in names:
            print(make(n, args.out, noise=args.noise, seed=args.seed, force=args.force))
    except ScriptError as exc:
        print(f"own_robot_logs: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
