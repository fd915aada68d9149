"""``hri robot show`` and ``hri robot fk``."""

from __future__ import annotations

import click
import numpy as np
from rich.table import Table

from cli.common import console, emit_json, parse_floats
from hri_tools import config as cfg
from hri_tools.robot import load_robot


def _model(config_path: str | None):
    c = cfg.load(config_path)
    return c, load_robot(c.robot)


@click.group()
def robot() -> None:
    """The robot model: chains, joints, limits, FK and Jacobians."""


@robot.command()
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="YAML configuration merged over the defaults.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of tables.")
def show(config_path: str | None, as_json: bool) -> None:
    """Chains, joints with position and velocity limits, and link radii."""
    c, model = _model(config_path)
    chains = {name: {"base": model.chain(name).base, "tip": model.chain(name).tip,
                     "joints": list(model.chain(name).joint_names)}
              for name in model.chain_names}
    joints = [{"name": j.name, "type": j.type, "parent": j.parent, "child": j.child,
               "lower": j.lower, "upper": j.upper, "velocity": j.velocity}
              for j in model.joints]
    segments = {n: {"link": s.link, "end": s.end, "radius": s.radius}
                for n, s in c.robot.segments.items()}
    if as_json:
        emit_json({"robot": model.name, "urdf": c.robot.urdf or "bundled:dia10_stand_in",
                   "chains": chains, "joints": joints, "segments": segments,
                   "controlled_chain": c.robot.controlled_chain})
        return
    console.print(f"[bold]{model.name}[/bold]: {model.n} movable joints, "
                  f"{len(model.links)} links; controlled chain "
                  f"[cyan]{c.robot.controlled_chain}[/cyan]")
    t = Table(title="Chains")
    for col in ("chain", "base", "tip", "joints"):
        t.add_column(col)
    for name, ch in chains.items():
        t.add_row(name, ch["base"], ch["tip"], str(len(ch["joints"])))
    console.print(t)
    t = Table(title="Joints")
    for col in ("joint", "lower (rad)", "upper (rad)", "max vel (rad/s)"):
        t.add_column(col, justify="right" if "(" in col else "left")
    for j in joints:
        t.add_row(j["name"], f"{j['lower']:+.3f}", f"{j['upper']:+.3f}",
                  f"{j['velocity']:.3f}")
    console.print(t)
    t = Table(title="Link radii (filters and avoidance)")
    for col in ("segment", "from link", "to link", "radius (m)"):
        t.add_column(col, justify="right" if "(" in col else "left")
    for n, s in segments.items():
        t.add_row(n, s["link"], s["end"], f"{s['radius']:.3f}")
    console.print(t)


@robot.command()
@click.option("--chain", "chain_name", default="arm_left", show_default=True,
              help="Chain name (arm_left, arm_right).")
@click.option("--q", "q_text", required=True, help="Joint angles, comma-separated (rad).")
@click.option("--degrees", is_flag=True, help="--q is in degrees.")
@click.option("--link", default=None, help="Link of the point (default: the chain's tip).")
@click.option("--point", "point_text", default=None,
              help="Point X,Y,Z in the link's frame (m); default its origin.")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def fk(chain_name: str, q_text: str, degrees: bool, link: str | None,
       point_text: str | None, config_path: str | None, as_json: bool) -> None:
    """Pose of a link (or position of a point on it) and its 6×n Jacobian (2.27)."""
    _, model = _model(config_path)
    chain = model.chain(chain_name)
    q = parse_floats(q_text, "--q")
    if degrees:
        q = np.deg2rad(q)
    q = chain.check_q(q)
    link = link or chain.tip
    T = chain.link_pose(q, link)
    point = parse_floats(point_text, "--point") if point_text is not None else None
    if point is not None and point.shape != (3,):
        raise click.BadParameter("expected three numbers X,Y,Z", param_hint="--point")
    J = chain.jacobian(q, link, point)
    p = T[:3, :3] @ point + T[:3, 3] if point is not None else T[:3, 3]
    w = chain.manipulability(q)
    if as_json:
        out = {"chain": chain_name, "link": link, "q": q, "jacobian": J,
               "manipulability": w}
        if point is None:
            out["pose"] = T
        else:
            out["point_in_link"] = point
            out["point"] = p
        emit_json(out)
        return
    console.print(f"chain [cyan]{chain_name}[/cyan], link [cyan]{link}[/cyan]")
    if point is None:
        t = Table(title="Pose (base frame)", show_header=False)
        for row in T:
            t.add_row(*(f"{v:+.6f}" for v in row))
    else:
        t = Table(title="Point (base frame, m)")
        for col in "xyz":
            t.add_column(col, justify="right")
        t.add_row(*(f"{v:+.6f}" for v in p))
    console.print(t)
    t = Table(title=f"Geometric Jacobian (2.27), 6×{chain.n}")
    t.add_column("")
    for name in chain.joint_names:
        t.add_column(name.rsplit("joint_", 1)[-1], justify="right")
    for label, row in zip(("vx", "vy", "vz", "wx", "wy", "wz"), J, strict=True):
        t.add_row(label, *(f"{v:+.3f}" for v in row))
    console.print(t)
    console.print(f"manipulability w(θ) = {w:.6g} (3.39)")


COMMANDS = [robot]
