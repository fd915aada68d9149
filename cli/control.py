"""``hri simulate`` (Table 3.1 on the pybullet plant) and ``hri control`` (the
controller's field plots and status codes)."""

from __future__ import annotations

from pathlib import Path

import click
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from cli.common import POSITIVE, console, emit_json, err_console, writes_outputs
from cli.replay import FIGURE_FORMATS
from hri_tools import config as cfg


def _fmt(v: object, unit: str = "", digits: int = 3) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.{digits}f}{unit}"
    return str(v)


@click.command("simulate")
@writes_outputs(inputs=("config_path",))
@click.option("--scenario", required=True, help="sim1 … sim6 (or another scenario name/file).")
@click.option("--no-avoidance", "no_avoidance", is_flag=True,
              help="Run without the repulsive fields (links, EE, Algorithm I); the §3.4 "
                   "tracking → regulation switch stays on.")
@click.option("--compare", is_flag=True, help="Run with and without avoidance.")
@click.option("-o", "--output", "output", type=click.Path(file_okay=False), default=None,
              help="Directory for metrics.json and the figures (default: simulate-SCENARIO).")
@click.option("--duration", type=POSITIVE, default=None,
              help="Simulated seconds (default: the scenario's duration).")
@click.option("--no-figures", "no_figures", is_flag=True, help="Write metrics.json only.")
@click.option("--figure-format", type=click.Choice(FIGURE_FORMATS), default="png",
              show_default=True, help="Figures as PNG (200 dpi), SVG or PDF.")
@click.option("--plant", type=click.Choice(["inner_loop", "pybullet", "kinematic"]),
              default=None,
              help="inner_loop (default): the joint velocity loop in closed form; pybullet: "
                   "the same loop through pybullet's inverse + forward dynamics (equal to "
                   "rounding, slower); kinematic: θ ← θ + u dt (3.1).")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="YAML configuration merged over the defaults (controller, robot).")
@click.option("--json", "as_json", is_flag=True, help="Print the metrics (no time series).")
def simulate_cmd(scenario: str, no_avoidance: bool, compare: bool, output: str | None,
                 duration: float | None, no_figures: bool, figure_format: str,
                 plant: str | None,
                 config_path: str | None, as_json: bool, force: bool) -> None:
    """Run a Table 3.1 simulation: the controller on the simulated robot at 500 Hz.

    --no-avoidance turns off both repulsive fields and Algorithm I; the §3.4
    tracking → regulation switch stays on (it is part of the task), so that
    --compare isolates the fields."""
    from hri_tools.atomic import check_output, staged_folders
    from hri_tools.errors import InputError
    from hri_tools.replay.sim_report import simulate, summary

    if no_avoidance and compare:
        raise InputError("--no-avoidance and --compare exclude each other")
    if duration is not None and not duration > 0:
        raise InputError(f"--duration must be > 0, got {duration}")
    mode = "compare" if compare else "no_avoidance" if no_avoidance else "avoidance"
    config = cfg.load(config_path)
    out_dir = output or f"simulate-{Path(scenario).stem}"
    check_output(out_dir, inputs=(config_path, scenario), force=force, folder=True)
    columns = (TextColumn("[bold]simulating[/bold] {task.description}"), BarColumn(),
               TextColumn("{task.completed}/{task.total} cycles"), TimeElapsedColumn())
    with Progress(*columns, console=err_console, transient=True,
                  disable=as_json or not err_console.is_terminal) as bar:
        tasks: dict[str, int] = {}

        def progress(label: str, done: int, total: int) -> None:
            if label not in tasks:
                tasks[label] = bar.add_task(f"{scenario} ({label.replace('_', ' ')})",
                                            total=total)
            bar.update(tasks[label], completed=done, total=total)

        with staged_folders([out_dir], force=force) as staged:
            metrics = simulate(scenario, str(staged[Path(out_dir)]), mode=mode, config=config,
                               duration=duration, figures=not no_figures,
                               figure_format=figure_format, plant=plant,
                               progress=progress)
    s = summary(metrics)
    if as_json:
        emit_json(s | {"output": out_dir})
        return
    runs = list(s["runs"].values())
    t = Table(title=f"{s['scenario']}: {s['scenario_description']} "
                    f"({runs[0]['options']['plant']} plant)")
    t.add_column("metric")
    for label in s["runs"]:
        t.add_column(label.replace("_", " "), justify="right")

    def row(name: str, get) -> None:
        t.add_row(name, *[get(r) for r in runs])

    row("cycles", lambda r: str(r["cycles"]))
    row("stopped", lambda r: r["stopped"] or "no")
    row("task completed", lambda r: "yes" if r["task_completed"] else "no")
    row("‖e_p‖ rms / max (m)", lambda r: f"{_fmt(r['position_error_rms_m'], '', 4)} / "
        f"{_fmt(r['position_error_max_m'], '', 4)}")
    row("orientation error final (rad)", lambda r: _fmt(r["orientation_error_final_rad"], "", 4))
    row("waypoints reached", lambda r: (f"{r['waypoints']['reached']}/{r['waypoints']['count']}"
                                        if r["waypoints"] else "—"))
    row("min link distance η (m)", lambda r: _fmt(r["min_link_eta_m"]))
    row("min EE-obstacle distance (m)", lambda r: _fmt(r["min_ee_obstacle_distance_m"]))
    row("true min chain-obstacle, pybullet (m)",
        lambda r: _fmt(r["true_min_chain_obstacle_distance_m"]))
    row("switches", lambda r: str(r["switch_count"]))
    console.print(t)
    c = s.get("comparison")
    if c and c["difference"]["min_link_eta_m"] is not None:
        diff = c["difference"]["min_link_eta_m"]
        verdict = "[green]larger[/green]" if diff > 0 else "[red]not larger[/red]"
        console.print(f"minimum link-obstacle distance η with avoidance "
                      f"{c['with_avoidance']['min_link_eta_m']:.3f} m vs "
                      f"{c['without_avoidance']['min_link_eta_m']:.3f} m without "
                      f"({1e3 * diff:+.1f} mm): {verdict}")
    for claim in s.get("claims", []):  # the row's claims (the ones against other rows:
        mark = "[green]shown[/green]" if claim["shown"] else "[red]not shown[/red]"
        console.print(f"{mark}: {claim['claim']} ({claim['detail']})")  # make_simulations.py)
    console.print(f"wrote [bold]{out_dir}/metrics.json[/bold]"
                  + (f" and {len(s['figures'])} figures" if s["figures"] else ""))


@click.group("control")
def control() -> None:
    """The kinematic controller: field plots and status codes."""


@control.command("fields")
@writes_outputs(folders=("output",))
@click.option("-o", "--output", "output", type=click.Path(file_okay=False), required=True,
              help="Directory for the PNGs.")
@click.option("--json", "as_json", is_flag=True, help="Print the written paths as JSON.")
def fields_cmd(output: str, as_json: bool, force: bool) -> None:
    """Regenerate Figs. 3.2, 3.3, 3.4, 3.6 and Algorithm I's turn angle."""
    from hri_tools.atomic import staged_folders
    from hri_tools.control.field_plots import FIGURES, plot_fields

    with staged_folders([output], force=force) as staged:
        names = [p.name for p in plot_fields(staged[Path(output)])]
    paths = [Path(output) / n for n in names]
    if as_json:
        emit_json({"figures": [str(p) for p in paths]})
        return
    t = Table(title="Field plots")
    t.add_column("file")
    t.add_column("shows")
    for p, (what, _) in zip(paths, FIGURES.values(), strict=True):
        t.add_row(str(p), what)
    console.print(t)


@control.command("status-codes")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def status_codes_cmd(as_json: bool) -> None:
    """The per-cycle status flags of the controller."""
    from hri_tools.control.status import FLAGS, MEANING

    rows = [{"name": f.name.lower(), "value": int(f), "meaning": MEANING[f]}
            for f in FLAGS if f.name]
    if as_json:
        emit_json(rows)
        return
    t = Table(title="Controller status flags")
    for col in ("flag", "value", "meaning"):
        t.add_column(col)
    for r in rows:
        t.add_row(r["name"], str(r["value"]), r["meaning"])
    console.print(t)
