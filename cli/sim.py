"""``hri record`` (a scenario into a log) and ``hri scenarios`` (the bundled ones)."""

from __future__ import annotations

import click
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from cli.common import POSITIVE, SEED, console, emit_json, err_console, writes_outputs


@click.command("record")
@writes_outputs(inputs=("scenario", "config_path"), files=("output",))
@click.option("--scenario", "scenario", required=True,
              help="Bundled scenario name (see `hri scenarios`) or a scenario .yaml file.")
@click.option("-o", "--output", "output", required=True, type=click.Path(dir_okay=False),
              help="Log to write (.mcap).")
@click.option("--duration", type=POSITIVE, default=None,
              help="Seconds to record (default: the scenario's duration).")
@click.option("--resolution", default="320x240", show_default=True,
              help="Depth and RGB resolution: 320x240 or 640x480.")
@click.option("--seed", type=SEED, default=0, show_default=True,
              help="Seed of the sensor noise; the same seed gives the same bytes.")
@click.option("--no-rgb", "no_rgb", is_flag=True, help="Do not render or log the RGB camera.")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="YAML configuration merged over the defaults (robot, sensor).")
@click.option("--controller", is_flag=True,
              help="Closed loop: the controller drives the robot, seeing the world only "
                   "through the Kinect and the robot filter (joint states at 500 Hz).")
@click.option("--method", type=click.Choice(["spheres", "cylinders", "ellipsoids"]),
              default=None, help="Robot filter of the closed loop (default: config).")
@click.option("--no-avoidance", is_flag=True, help="Closed loop without the repulsive fields.")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON summary.")
def record_cmd(scenario: str, output: str, duration: float | None, resolution: str, seed: int,
               no_rgb: bool, config_path: str | None, controller: bool, method: str | None,
               no_avoidance: bool, as_json: bool) -> None:
    """Run a scenario on the simulated robot and Kinect and write a log with ground truth.

    Scripted robot motion by default; with --controller, the dissertation's
    controller closes the loop through the synthetic Kinect (as in §4.4)."""
    from hri_tools import config as cfg
    from hri_tools.sim.record import parse_resolution, record

    if not controller and (method is not None or no_avoidance):
        raise click.UsageError("--method and --no-avoidance need --controller")
    res = parse_resolution(resolution)
    config = cfg.load(config_path)
    columns = (TextColumn("[bold]recording[/bold] {task.description}"), BarColumn(),
               TextColumn("{task.completed:.1f}/{task.total:.1f} s"), TimeElapsedColumn())
    with Progress(*columns, console=err_console, transient=True, disable=as_json) as bar:
        task = bar.add_task(scenario, total=1.0)

        def progress(t: float, total: float) -> None:
            bar.update(task, completed=t, total=total)

        if controller:
            from hri_tools.replay.closed_loop import record_closed_loop

            result, _ = record_closed_loop(scenario, output, config=config, method=method,
                                           avoidance=not no_avoidance, duration=duration,
                                           resolution=res, seed=seed, rgb=not no_rgb,
                                           progress=progress, handle_signals=True)
        else:
            result = record(scenario, output, duration=duration, resolution=res, seed=seed,
                            rgb=not no_rgb, config=config, progress=progress,
                            handle_signals=True)
    summary = {"path": str(result.path), "scenario": result.scenario,
               "duration": result.duration, "seed": result.seed,
               "resolution": f"{result.resolution[0]}x{result.resolution[1]}",
               "rgb": not no_rgb, "frames": result.frames, "joint_states": result.joint_states,
               "bytes": result.bytes, "controller": controller}
    if as_json:
        emit_json(summary)
        return
    console.print(f"wrote [bold]{result.path}[/bold]: scenario [cyan]{result.scenario}[/cyan], "
                  f"{result.duration:g} s, {result.frames} camera frames "
                  f"({summary['resolution']}), {result.joint_states} joint states, "
                  f"{result.bytes / 1e6:.1f} MB, seed {result.seed}")


@click.command("scenarios")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def scenarios_cmd(as_json: bool) -> None:
    """The bundled scenarios: Table 3.1's simulations, the experiments, calibration."""
    from hri_tools.sim.scenarios import list_scenarios

    rows = [s.summary() for s in list_scenarios()]
    if as_json:
        emit_json(rows)
        return
    t = Table(title="Scenarios (hri record --scenario NAME; --json for descriptions)")
    for col in ("name", "task", "control", "avoidance", "obstacles", "s"):
        t.add_column(col, justify="right" if col in ("obstacles", "s") else "left",
                     no_wrap=True)
    for r in rows:
        obs = f"{r['obstacles']}" + (" (operator)" if r["operators"] else "")
        t.add_row(r["name"], r["task"], r["control"], "+".join(r["avoidance"]) or "-", obs,
                  f"{r['duration']:g}")
    console.print(t)
