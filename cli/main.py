"""The ``hri`` console script: a click group that only parses, calls and renders.

The group is lazy: each command is registered here by name with the module that
defines it and its one-line help, and its module is imported only when the command
runs (or its own ``--help`` or completion is asked for). ``hri --version``,
``hri --help`` and TAB completion of the command names import no library code.
Errors raised on purpose by the library become one line on stderr and an exit code
(2 bad input, 1 failed check).
"""

from __future__ import annotations

import importlib
import sys
import time
from typing import Any, NamedTuple

import click

#: perf_counter() when this module was imported: for the console script (and
#: ``python -m``), the start of the command less the interpreter's own start-up.
IMPORTED = time.perf_counter()
#: When the running command started (:func:`command_started`): set by :func:`main`.
_started: float | None = None


def command_started() -> float:
    """perf_counter() at the start of the running command: the import of cli.main
    when run as the console script, else (in-process) now."""
    return time.perf_counter() if _started is None else _started


class Entry(NamedTuple):
    """Where a command lives and what ``hri --help`` says about it."""

    module: str
    attr: str
    help: str


#: Every command, in the order of ``hri --help`` (the one list: tests/cli/test_cli_main.py
#: checks that every top-level command in cli/ is here, with the first paragraph of its
#: own help).
COMMANDS: dict[str, Entry] = {
    "replay": Entry("cli.replay", "replay_cmd",
                    "What would the controller have done? Replay LOGS and write "
                    "metrics.json, the figures and replay.mcap (opens in Foxglove). Each "
                    "output folder appears complete or not at all."),
    "view": Entry("cli.view", "view_cmd",
                  "Serve LOG (or the replay.mcap of an `hri replay` output DIR) to "
                  "Foxglove over its WebSocket protocol, in log-time order at --speed; "
                  "Ctrl-C stops."),
    "compare": Entry("cli.compare", "compare_cmd",
                     "The differences between two runs: the metrics of two output folders "
                     "of hri replay or hri simulate (A, B, B − A, B / A) and the settings "
                     "that differ."),
    "record": Entry("cli.sim", "record_cmd",
                    "Run a scenario on the simulated robot and Kinect and write a log "
                    "with ground truth."),
    "scenarios": Entry("cli.sim", "scenarios_cmd",
                       "The bundled scenarios: Table 3.1's simulations, the experiments, "
                       "calibration."),
    "simulate": Entry("cli.control", "simulate_cmd",
                      "Run a Table 3.1 simulation: the controller on the simulated robot "
                      "at 500 Hz."),
    "calibrate": Entry("cli.calibrate", "calibrate",
                       "Estimate the camera pose T_bc and the depth sensor pose "
                       "T_bd = T_bc T_cd."),
    "filter": Entry("cli.filter", "filter_cmd",
                    "Remove the robot from LOG's depth frames: spheres, cylinders or "
                    "ellipsoids (§4.3), with the out-of-reach crop; write clouds and "
                    "labels, or compare the methods."),
    "info": Entry("cli.logs", "info",
                  "Duration, topics, types, counts, rates, sizes, encodings, cameras, "
                  "joints of LOG."),
    "doctor": Entry("cli.logs", "doctor",
                    "Structural checks of LOG, listed as passed / warned / failed."),
    "convert": Entry("cli.logs", "convert",
                     "Convert a ROS 1 .bag or ROS 2 bag (sqlite3/mcap) SRC into an hri log "
                     "OUT.mcap."),
    "control": Entry("cli.control", "control",
                     "The kinematic controller: field plots and status codes."),
    "robot": Entry("cli.robot", "robot",
                   "The robot model: chains, joints, limits, FK and Jacobians."),
    "config": Entry("cli.config_cmd", "config_group",
                    "The configuration: robot, sensor, filter and controller parameters."),
}


def load_command(name: str) -> click.Command:
    """Import the module of command ``name`` and return its click command."""
    entry = COMMANDS[name]
    command = getattr(importlib.import_module(entry.module), entry.attr)
    if not isinstance(command, click.Command):  # pragma: no cover - a wiring mistake
        raise TypeError(f"{entry.module}.{entry.attr} is not a click command")
    return command


class LazyGroup(click.Group):
    """A click group whose commands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMANDS:
            return None
        return load_command(cmd_name)

    def _stub(self, name: str) -> click.Command:
        """A command that only carries the registered help (nothing imported)."""
        return click.Command(name, help=COMMANDS[name].help)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        limit = formatter.width - 6 - max(len(name) for name in COMMANDS)
        rows = [(name, self._stub(name).get_short_help_str(limit)) for name in COMMANDS]
        with formatter.section("Commands"):
            formatter.write_dl(rows)

    def shell_complete(self, ctx: click.Context, incomplete: str) -> list[Any]:
        from click.shell_completion import CompletionItem

        items = [CompletionItem(name, help=self._stub(name).get_short_help_str())
                 for name in COMMANDS if name.startswith(incomplete)]
        return items + click.Command.shell_complete(self, ctx, incomplete)


def _version() -> str:
    from hri_tools import __version__

    return f"hri {__version__}"


def _print_version(ctx: click.Context, _param: click.Parameter, value: bool) -> None:
    if not value or ctx.resilient_parsing:
        return
    click.echo(_version())
    ctx.exit()


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True,
              callback=_print_version, help="Show the version and exit.")
def hri() -> None:
    """Log replay and offline analysis for the DIA10 + Kinect safety system."""


def main() -> None:
    """Entry point: run the group, turning library errors into one-line messages."""
    global _started
    _started = IMPORTED
    from cli import common
    from cli.compiling import compile_notice

    try:
        with compile_notice(common.err_console):
            code = common.run(hri)
    finally:
        _started = None
    sys.exit(code)


if __name__ == "__main__":
    main()
