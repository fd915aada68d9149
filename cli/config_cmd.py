"""``hri config show`` and ``hri config check``."""

from __future__ import annotations

import click
from rich.syntax import Syntax

from cli.common import console, emit_json
from hri_tools import config as cfg
from hri_tools.errors import short


@click.group("config")
def config_group() -> None:
    """The configuration: robot, sensor, filter and controller parameters."""


@config_group.command()
@click.argument("path", required=False, type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def show(path: str | None, as_json: bool) -> None:
    """Print the effective configuration (PATH merged over the defaults)."""
    c = cfg.load(path)
    if as_json:
        emit_json({"config": c.to_dict(), "digest": c.digest()})
        return
    console.print(Syntax(cfg.to_yaml(c), "yaml", theme="ansi_dark", background_color="default"))
    console.print(f"# digest sha256:{c.digest()[:16]}", style="dim")


def _check_robot(c: cfg.Config, path: str) -> None:
    """The robot part as the commands use it: the URDF loads, every chain is built,
    every segment and the target name a link of the robot."""
    from hri_tools.errors import HriError
    from hri_tools.robot import load_robot

    try:
        model = load_robot(c.robot)
        for name in c.robot.chains:
            model.chain(name)
    except HriError as exc:
        raise cfg.ConfigError(f"{path}: robot: {exc}", "robot") from None
    links = set(model.links)
    for name, seg in c.robot.segments.items():
        for end in (seg.link, seg.end):
            if end not in links:
                raise cfg.ConfigError(f"{path}: robot.segments.{name}: unknown link "
                                      f"{short(end)}", f"robot.segments.{name}")
    if c.robot.target_link not in links:
        raise cfg.ConfigError(f"{path}: robot.target_link: unknown link "
                              f"{short(c.robot.target_link)}", "robot.target_link")


@config_group.command()
@click.argument("path", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def check(path: str, as_json: bool) -> None:
    """Validate PATH as every command would; exit 2 naming the first bad key."""
    c = cfg.load(path)
    _check_robot(c, path)
    if as_json:
        emit_json({"path": path, "ok": True, "digest": c.digest()})
        return
    console.print(f"{path}: ok")
