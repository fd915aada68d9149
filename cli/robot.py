"""``hri robot show`` and ``hri robot fk``."""

from __future__ import annotations

from pathlib import Path

import click
from rich.table import Table

from cli.common import SEED, CheckedFloat, console, emit_json, parse_floats, writes_outputs
from hri_tools import config as cfg


def _model(config_path: str | None):
    from hri_tools.robot import load_robot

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
        import numpy as np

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


def _fit_rows(fit) -> list[dict]:
    rows = []
    for lf in fit.links:
        for name, c in zip(fit.segment_names(lf), lf.cylinders, strict=True):
            rows.append({"segment": name, "link": lf.link, "radius": c.radius,
                         "offset": c.a, "end_offset": c.b})
    return rows


@robot.command()
@click.argument("urdf", type=click.Path(dir_okay=False))
@click.option("-o", "--output", default=None, type=click.Path(dir_okay=False),
              help="Write the robot profile (a configuration: URDF, chain, segments).")
@click.option("--padding", default=0.0, show_default=True, type=CheckedFloat(0.0, 1.0),
              help="Grow every fitted cylinder all round by this (m).")
@click.option("--max-per-link", default=3, show_default=True, type=click.IntRange(1, 8),
              help="Cylinders per link at most (more where one would be loose).")
@click.option("--min-gain", default=0.1, show_default=True, type=CheckedFloat(0.0, 1.0),
              help="Cut a link's cylinder in two when that saves this fraction of its "
                   "capsule volume π r² (ℓ + 4r/3).")
@click.option("--seed", default=0, show_default=True, type=SEED,
              help="Seed of the coverage and volume sampling.")
@click.option("--plot", "plot_path", default=None, type=click.Path(dir_okay=False),
              help="Write a PNG of the fit (three views at q = 0).")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@writes_outputs(inputs=("urdf",), files=("output", "plot_path"))
def shapes(urdf: str, output: str | None, padding: float, max_per_link: int, min_gain: float,
           seed: int, plot_path: str | None, as_json: bool) -> None:
    """Fit bounding segments (cylinders, in each link's frame) to URDF's link geometry
    and report per link the coverage and the volume over the convex hull."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    from cli.common import err_console
    from hri_tools.atomic import write_text
    from hri_tools.robot import RobotError, RobotModel, load_urdf
    from hri_tools.robot.profile import checked_profile_yaml, main_chain
    from hri_tools.robot.shape_fit import fit_robot

    desc = load_urdf(urdf)
    try:  # a profile needs the arm: refuse before fitting every link
        base, tip = main_chain(desc)
        chain: dict | None = {"base": base, "tip": tip}
    except RobotError:
        if output is not None:
            raise
        chain = None  # no arm: shapes without a profile chain
    with Progress(TextColumn("fitting {task.description}"), BarColumn(), MofNCompleteColumn(),
                  console=err_console, transient=True,
                  disable=as_json or not err_console.is_terminal) as bar:
        task = bar.add_task("", total=None)

        def progress(done: int, total: int, link: str) -> None:
            bar.update(task, completed=done, total=total, description=link)

        fit = fit_robot(urdf, padding=padding, max_parts=max_per_link, min_gain=min_gain,
                        seed=seed, progress=progress)
    command = " ".join(["hri robot shapes", Path(urdf).name]
                       + ([f"--padding {padding:g}"] if padding else [])
                       + ([f"--max-per-link {max_per_link}"] if max_per_link != 3 else [])
                       + ([f"--min-gain {min_gain:g}"] if min_gain != 0.1 else [])
                       + ([f"--seed {seed}"] if seed else []))
    if output is not None:  # validated by the configuration loader before writing
        write_text(output, checked_profile_yaml(fit, desc, command))
    if plot_path is not None:
        from hri_tools.robot.shape_plot import plot_fit

        plot_fit(fit, RobotModel(desc), plot_path, seed=seed)
    links = [{"link": lf.link, "source": lf.source, "kinds": list(lf.kinds),
              "segments": len(lf.cylinders), "coverage": lf.coverage, "samples": lf.samples,
              "hull_volume": lf.hull_volume, "shapes_volume": lf.shapes_volume,
              "volume_ratio": lf.volume_ratio} for lf in fit.links]
    if as_json:
        emit_json({"urdf": str(Path(urdf).resolve()), "robot": desc.name, "padding": padding,
                   "seed": seed, "chain": chain, "links": links,
                   "no_geometry": list(fit.skipped), "segments": _fit_rows(fit),
                   "output": output, "plot": plot_path})
        return
    t = Table(title=f"{desc.name}: fitted segments per link (link frames)")
    for col in ("link", "geometry", "segments", "coverage (%)", "hull (cm³)",
                "shapes (cm³)", "volume ratio"):
        t.add_column(col, justify="left" if col in ("link", "geometry") else "right")
    for row in links:
        t.add_row(row["link"], f"{row['source']}: {', '.join(row['kinds'])}",
                  str(row["segments"]), f"{100 * row['coverage']:.2f}",
                  f"{1e6 * row['hull_volume']:.0f}", f"{1e6 * row['shapes_volume']:.0f}",
                  "—" if row["volume_ratio"] is None else f"{row['volume_ratio']:.2f}")
    console.print(t)
    if fit.skipped:
        console.print(f"no geometry (no segment): {', '.join(fit.skipped)}")
    if chain is not None:
        console.print(f"chain [cyan]arm[/cyan]: {chain['base']} → {chain['tip']}")
    for path, what in ((output, "profile"), (plot_path, "figure")):
        if path is not None:
            console.print(f"{what} written to {path}")
