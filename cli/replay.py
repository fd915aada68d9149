"""``hri replay``: re-run the controller against logged scenes."""

from __future__ import annotations

from pathlib import Path

import click
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from cli.common import NON_NEGATIVE, console, emit_json, err_console, writes_outputs

#: hri_tools.replay.report.COMPARE and hri_tools.replay.tasks.TASKS, spelled out so that
#: ``hri replay --help`` and completion import no library code (tests/cli checks them).
COMPARE = ("avoidance", "methods")
TASKS = ("from-log", "regulation", "waypoints", "circle")


def _fmt(v: object, unit: str = "", scale: float = 1.0) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v * scale:.3g}{unit}"
    return str(v)


@click.command("replay")
@writes_outputs(inputs=("logs", "extrinsics", "config_path"))
@click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--method", type=click.Choice(["spheres", "cylinders", "ellipsoids"]),
              default=None, help="Robot filter (default: config filter.method).")
@click.option("--extrinsics", type=click.Path(dir_okay=False), default=None,
              help="Camera extrinsics from `hri calibrate` (default: the log's /tf_static, "
                   "else its ground truth).")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="YAML configuration merged over the defaults.")
@click.option("--task", type=click.Choice(TASKS), default="from-log", show_default=True)
@click.option("--no-avoidance", is_flag=True, help="Switch both repulsive fields off.")
@click.option("--start", type=NON_NEGATIVE, default=None,
              help="Start (s from the first joint state).")
@click.option("--end", type=NON_NEGATIVE, default=None,
              help="End (s from the first joint state).")
@click.option("--compare", type=click.Choice(COMPARE), is_flag=False, flag_value="avoidance",
              default=None, help="Side by side: with/without avoidance (bare --compare), or "
                                 "every filter method (--compare methods).")
@click.option("--remove-at", type=click.Choice(["logged", "replayed", "both"]),
              default="both", show_default=True,
              help="Which robot the filter removes: as logged, as replayed, or both.")
@click.option("--plant", "plant_mode", type=click.Choice(["inner_loop", "kinematic"]),
              default=None, help="Plant (default: the log's, else inner_loop).")
@click.option("-o", "--output", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Output folder (default: replay-<log name>; one subfolder per log when "
                   "several).")
@click.option("--no-figures", is_flag=True, help="Skip the PNG figures.")
@click.option("--no-mcap", is_flag=True, help="Skip replay.mcap.")
@click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Logs replayed at once (local processes).")
@click.option("--dask", "dask_address", default=None,
              help="Run on an existing Dask cluster (scheduler address).")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def replay_cmd(logs: tuple[str, ...], method: str | None, extrinsics: str | None,
               config_path: str | None, task: str, no_avoidance: bool, start: float | None,
               end: float | None, compare: str | None, remove_at: str, plant_mode: str | None,
               out_dir: str | None, no_figures: bool, no_mcap: bool, jobs: int,
               dask_address: str | None, as_json: bool, force: bool) -> None:
    """What would the controller have done? Replay LOGS and write metrics.json, the
    figures and replay.mcap (opens in Foxglove). Each output folder appears complete
    or not at all."""
    import time

    from cli.main import command_started

    started = command_started()  # the process start for the console script
    from hri_tools import config as cfg
    from hri_tools.atomic import check_output, staged_folders
    from hri_tools.errors import CheckFailedError
    from hri_tools.replay.report import ReplayJob, run_job, run_many
    from hri_tools.replay.run import ReplayOptions

    config = cfg.load(config_path)
    for log in logs:
        if not Path(log).is_file():
            raise click.BadParameter(f"{log}: no such file", param_hint="LOGS")
    options = ReplayOptions(method=method, task=task, avoidance=not no_avoidance, start=start,
                            end=end, remove_at=remove_at, extrinsics=extrinsics,
                            plant_mode=plant_mode)
    if start is not None and end is not None and not end > start:
        raise click.BadParameter(f"--end {end:g} must be after --start {start:g}",
                                 param_hint="--end")
    base = Path(out_dir) if out_dir else None
    dirs = [Path(f"replay-{Path(log).stem}") if base is None else
            (base / Path(log).stem if len(logs) > 1 else base) for log in logs]
    for d in dirs:
        check_output(d, inputs=(*logs, extrinsics, config_path), force=force, folder=True)
    columns = (TextColumn("[bold]replaying[/bold] {task.description}"), BarColumn(),
               TextColumn("{task.completed:.1f}/{task.total:.1f}"), TimeElapsedColumn())
    with staged_folders(dirs, force=force) as staged, \
            Progress(*columns, console=err_console, transient=True,
                     disable=as_json or not err_console.is_terminal) as bar:
        job_list = [ReplayJob(log, str(staged[d]), config, options, compare, not no_figures,
                              not no_mcap) for log, d in zip(logs, dirs, strict=True)]
        if len(job_list) == 1 and dask_address is None:
            tid = bar.add_task(Path(logs[0]).name + " (s)", total=1.0)
            results = [run_job(job_list[0], lambda t, total: bar.update(
                tid, completed=t, total=total))]
        else:
            tid = bar.add_task(f"{len(job_list)} logs", total=len(job_list))
            results = run_many(job_list, jobs, dask_address,
                               lambda done, total: bar.update(tid, completed=done))
    elapsed = time.perf_counter() - started  # the whole command: reading, loops, outputs
    for r, d in zip(results, dirs, strict=True):
        r["out_dir"] = str(d)
    truncated = [r for r in results if r["truncated"]]
    replayed = sum(r["replayed_s"] * len(r["seconds"]) for r in results)
    looped = sum(sum(r["seconds"].values()) for r in results)
    if as_json:
        emit_json({"results": results, "replayed_s": replayed, "loop_s": looped,
                   "command_s": elapsed})
    else:
        rows = (("task completed", "task_completed", "", 1.0),
                ("final position error", "final_position_error", " mm", 1e3),
                ("min link clearance (cloud)", "min_link_clearance", " m", 1.0),
                ("min EE-obstacle (cloud)", "min_ee_obstacle_distance", " m", 1.0),
                ("min robot-obstacle (truth)", "truth_min_robot_obstacle", " m", 1.0),
                ("time regulating", "regulating_s", " s", 1.0),
                ("switches", "switches", "", 1.0), ("local minima", "local_minima", "", 1.0),
                ("frames", "frames", "", 1.0), ("frames skipped", "skipped", "", 1.0),
                ("isolated points dropped", "isolated_points", "", 1.0),
                ("stopped", "stopped", "", 1.0))
        for r in results:
            t = Table(title=f"Replay of {Path(r['log']).name}")
            t.add_column("")
            for name in r["runs"]:
                t.add_column(name.replace("_", " "), justify="right")
            for label, key, unit, scale in rows:
                t.add_row(label, *(_fmt(h[key], unit, scale) for h in r["runs"].values()))
            console.print(t)
        for r in results:
            speed = r["replayed_s"] / max(sum(r["seconds"].values()), 1e-9) \
                * len(r["seconds"]) if r["replayed_s"] else 0.0
            console.print(f"{r['log']}: wrote {', '.join(r['files'])} in {r['out_dir']} "
                          f"(loop {speed:.1f}× real time)")
        console.print(f"replayed {replayed:.1f} s of log in {elapsed:.1f} s: the loop "
                      f"{replayed / max(looped, 1e-9):.1f}× real time ({looped:.1f} s), the "
                      f"whole command {replayed / max(elapsed, 1e-9):.1f}× (with reading "
                      f"and outputs)")
    if truncated:
        raise CheckFailedError("; ".join(r["truncated"] for r in truncated))
