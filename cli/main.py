"""The ``hri`` console script: a click group that only parses, calls and renders.

Each command group lives in its own module and exposes ``COMMANDS``, a list of
click commands or groups registered here. Errors raised on purpose by the
library become one line on stderr and an exit code (2 bad input, 1 failed check).
"""

from __future__ import annotations

import sys

import click

from cli import common

_MODULES = (
    "cli.robot",
    "cli.config_cmd",
    "cli.logs",
    "cli.sim",
    "cli.calibrate",
    "cli.filter",
    "cli.control",
    "cli.replay",
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(common.version_string(), "--version", message="%(version)s")
def hri() -> None:
    """Log replay and offline analysis for the DIA10 + Kinect safety system."""


def _register() -> None:
    import importlib

    for name in _MODULES:
        module = importlib.import_module(name)
        for command in module.COMMANDS:
            hri.add_command(command)


_register()


def main() -> None:
    """Entry point: run the group, turning library errors into one-line messages."""
    sys.exit(common.run(hri))


if __name__ == "__main__":
    main()
