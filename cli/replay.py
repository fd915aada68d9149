"""``hri replay``: re-run the controller against logged scenes."""

from __future__ import annotations

import contextlib
from pathlib import Path

import click
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from cli.common import NON_NEGATIVE, console, emit_json, err_console, writes_outputs
from cli.topic_options import topic_options

#: hri_tools.replay.report.COMPARE and hri_tools.replay.tasks.TASKS, spelled out so that
#: ``hri replay --help`` and completion import no library code (tests/cli checks them).
COMPARE = ("avoidance", "methods")
TASKS = ("auto", "from-log", "regulation", "waypoints", "circle")
#: hri_tools.plotting.FORMATS, spelled out for the same reason (hri simulate shares it).
FIGURE_FORMATS = ("png", "svg", "pdf")
SUMMARY_FILES = ("summary.csv", "summary.json")
#: The per-log table: label, headline key (docs/metrics.md), unit shown, scale.
ROWS = (("task completed", "task_completed", "", 1.0),
        ("final position error", "position_error_final_m", " mm", 1e3),
        ("min link clearance (cloud)", "min_link_clearance_m", " m", 1.0),
        ("min EE-obstacle (cloud)", "min_ee_obstacle_distance_m", " m", 1.0),
        ("min robot-obstacle (truth)", "true_min_robot_obstacle_distance_m", " m", 1.0),
        ("time regulating", "regulating_s", " s", 1.0),
        ("switches", "switch_count", "", 1.0), ("local minima", "local_minimum_count", "", 1.0),
        ("frames", "frames_processed", "", 1.0), ("frames skipped", "frames_skipped", "", 1.0),
        ("isolated points dropped", "isolated_points", "", 1.0),
        ("stopped", "stopped", "", 1.0))
#: The summary table over many logs (the columns that fit; summary.csv has all).
SUMMARY_ROWS = (("done", "task_completed", "", 1.0),
                ("‖e_p‖ end", "position_error_final_m", " mm", 1e3),
                ("clearance", "min_link_clearance_m", " m", 1.0),
                ("true min", "true_min_robot_obstacle_distance_m", " m", 1.0),
                ("switches", "switch_count", "", 1.0),
                ("minima", "local_minimum_count", "", 1.0))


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
@click.option("--task", type=click.Choice(TASKS), default="auto", show_default=True,
              help="auto: the configuration's task section, else the log's recorded "
                   "task, else the regulation at the start pose; from-log: the log's "
                   "(refused if it records none); a type: that task (the configuration's "
                   "or the log's description of it, else defaults).")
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
@click.option("--no-figures", is_flag=True, help="Skip the figures.")
@click.option("--figure-format", type=click.Choice(FIGURE_FORMATS), default="png",
              show_default=True, help="Figures as PNG (200 dpi), SVG or PDF.")
@click.option("--no-mcap", is_flag=True, help="Skip replay.mcap.")
@click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Logs replayed at once (local processes).")
@click.option("--dask", "dask_address", default=None,
              help="Run on an existing Dask cluster (scheduler address).")
@click.option("--view", is_flag=True,
              help="Serve the replay to Foxglove as it runs (one log; waits for a client; "
                   "docs/view.md).")
@click.option("--port", type=click.IntRange(0, 65535), default=8765, show_default=True,
              help="The --view server's port (0: any free port, printed).")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="The --view server's address (0.0.0.0: every interface).")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@topic_options
def replay_cmd(logs: tuple[str, ...], method: str | None, extrinsics: str | None,
               config_path: str | None, task: str, no_avoidance: bool, start: float | None,
               end: float | None, compare: str | None, remove_at: str, plant_mode: str | None,
               out_dir: str | None, no_figures: bool, figure_format: str, no_mcap: bool,
               jobs: int, dask_address: str | None, view: bool, port: int, host: str,
               as_json: bool, force: bool, topics: dict) -> None:
    """What would the controller have done? Replay LOGS and write metrics.json, the
    figures and replay.mcap (opens in Foxglove). Each output folder appears complete
    or not at all."""
    import time

    from cli.main import command_started

    started = command_started()  # the process start for the console script
    from hri_tools import config as cfg
    from hri_tools.atomic import check_output, staged_folders
    from hri_tools.errors import CheckFailedError
    from hri_tools.frames.topics import topics_from_config
    from hri_tools.replay.report import ReplayJob, run_job, run_many
    from hri_tools.replay.run import ReplayOptions

    config = cfg.load(config_path)
    for log in logs:
        if not Path(log).is_file():
            raise click.BadParameter(f"{log}: no such file", param_hint="LOGS")
    options = ReplayOptions(method=method, task=task, avoidance=not no_avoidance, start=start,
                            end=end, remove_at=remove_at, extrinsics=extrinsics,
                            plant_mode=plant_mode,
                            topics=topics_from_config(config.topics).overridden(**topics))
    if start is not None and end is not None and not end > start:
        raise click.BadParameter(f"--end {end:g} must be after --start {start:g}",
                                 param_hint="--end")
    ctx = click.get_current_context()
    for name in ("port", "host"):
        if not view and ctx.get_parameter_source(name) != click.core.ParameterSource.DEFAULT:
            raise click.BadParameter("only with --view (the live view's server)",
                                     param_hint=f"--{name}")
    if view and (len(logs) > 1 or dask_address is not None):
        raise click.BadParameter("the live view serves one log, replayed here (no --dask)",
                                 param_hint="--view")
    base = Path(out_dir) if out_dir else None
    dirs = [Path(f"replay-{Path(log).stem}") if base is None else
            (base / Path(log).stem if len(logs) > 1 else base) for log in logs]
    for d in dirs:
        check_output(d, inputs=(*logs, extrinsics, config_path), force=force, folder=True)
    summary_to = base if base is not None and len(logs) > 1 else None  # over many logs
    if summary_to is not None:
        for name in SUMMARY_FILES:
            check_output(summary_to / name, inputs=(*logs, extrinsics, config_path),
                         force=force)
    columns = (TextColumn("[bold]replaying[/bold] {task.description}"), BarColumn(),
               TextColumn("{task.completed:.1f}/{task.total:.1f}"), TimeElapsedColumn())
    with staged_folders(dirs, force=force) as staged, \
            Progress(*columns, console=err_console, transient=True,
                     disable=as_json or not err_console.is_terminal) as bar:
        job_list = [ReplayJob(log, str(staged[d]), config, options, compare, not no_figures,
                              not no_mcap, figure_format=figure_format)
                    for log, d in zip(logs, dirs, strict=True)]
        if len(job_list) == 1 and dask_address is None:
            tid = bar.add_task(Path(logs[0]).name + " (s)", total=1.0)
            with contextlib.ExitStack() as es:
                on_frame = None
                if view:  # the first run, named as in replay.mcap
                    from cli.view import live_view
                    from hri_tools.replay.report import variants

                    runs = variants(options, compare, config)
                    on_frame = es.enter_context(live_view(
                        config, port=port, host=host, run=runs[0][0],
                        single=len(runs) == 1))
                results = [run_job(job_list[0], lambda t, total: bar.update(
                    tid, completed=t, total=total), on_frame=on_frame)]
                if on_frame is not None:  # waiting for the viewer is not replaying
                    results[0]["seconds"][runs[0][0]] -= on_frame.waited_s
        else:
            tid = bar.add_task(f"{len(job_list)} logs", total=len(job_list))
            results = run_many(job_list, jobs, dask_address,
                               lambda done, total: bar.update(tid, completed=done))
    elapsed = time.perf_counter() - started  # the whole command: reading, loops, outputs
    for r, d in zip(results, dirs, strict=True):
        r["out_dir"] = str(d)
    summary = None
    if summary_to is not None:
        from hri_tools.replay.report import summary_document, write_summary

        summary = summary_document(results)
        write_summary(summary_to, summary)
    truncated = [r for r in results if r["truncated"]]
    for r in results:
        for note in r.get("notes", ()):
            err_console.print(f"hri: warning: {r['log']}: {note}", markup=False,
                              highlight=False, soft_wrap=True)
    replayed = sum(r["replayed_s"] * len(r["seconds"]) for r in results)
    looped = sum(sum(r["seconds"].values()) for r in results)
    if as_json:
        emit_json({"results": results, "replayed_s": replayed, "loop_s": looped,
                   "command_s": elapsed} | ({"summary": summary} if summary else {}))
    else:
        if summary is None:
            for r in results:
                t = Table(title=f"Replay of {Path(r['log']).name}")
                t.add_column("")
                for name in r["runs"]:
                    t.add_column(name.replace("_", " "), justify="right")
                for label, key, unit, scale in ROWS:
                    t.add_row(label, *(_fmt(h[key], unit, scale) for h in r["runs"].values()))
                console.print(t)
        else:
            t = Table(title=f"Summary of {len(results)} logs ({summary_to}/summary.csv, "
                            "summary.json)")
            for col in ("log", "run", *(label for label, *_ in SUMMARY_ROWS)):
                t.add_column(col, justify="left" if col in ("log", "run") else "right")
            for row in summary["rows"]:
                t.add_row(Path(row["log"]).stem, row["run"].replace("_", " "),
                          *(_fmt(row[key], unit, scale) for _, key, unit, scale in SUMMARY_ROWS))
            console.print(t)
        for r in results:
            speed = r["replayed_s"] / max(sum(r["seconds"].values()), 1e-9) \
                * len(r["seconds"]) if r["replayed_s"] else 0.0
            console.print(f"{r['log']}: wrote {', '.join(r['files'])} in {r['out_dir']} "
                          f"(loop {speed:.1f}× real time)")
        runs = sum(len(r["seconds"]) for r in results)
        each = ", the runs' times added" if runs > 1 else ""
        console.print(f"replayed {replayed:.1f} s of log in {elapsed:.1f} s: the loop "
                      f"{replayed / max(looped, 1e-9):.1f}× real time ({looped:.1f} s{each}), "
                      f"the whole command {replayed / max(elapsed, 1e-9):.1f}× (with reading "
                      f"and outputs)")
    if truncated:
        raise CheckFailedError("; ".join(r["truncated"] for r in truncated))
