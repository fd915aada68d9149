"""``hri config show`` and ``hri config check``."""

from __future__ import annotations

import click
from rich.syntax import Syntax

from cli.common import console, emit_json
from hri_tools import config as cfg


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


@config_group.command()
@click.argument("path", type=click.Path(dir_okay=False))
def check(path: str) -> None:
    """Validate PATH; exit 2 naming the first bad key."""
    cfg.load(path)
    console.print(f"{path}: ok")


COMMANDS = [config_group]
