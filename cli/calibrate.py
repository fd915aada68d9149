"""``hri calibrate``: remote camera calibration (§4.1) from observations, a log, or the
dissertation's simulation protocol."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import click
import numpy as np
from rich import box
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
from rich.table import Table

from cli.common import (
    NON_NEGATIVE,
    POSITIVE,
    SEED,
    console,
    emit_json,
    err_console,
    parse_floats,
    writes_outputs,
)
from cli.topic_options import topic_options
from hri_tools import config as cfg

if TYPE_CHECKING:
    from hri_tools.calibration.evaluation import TruthError
    from hri_tools.calibration.log_source import LogObservations, LogOptions
    from hri_tools.calibration.noise import NoiseModel
    from hri_tools.calibration.observations import Observations
    from hri_tools.geometry.camera import PinholeCamera

#: The library's constants the options show (hri_tools.calibration.protocol, .solvers,
#: hri_tools.logs.schemas), spelled out so that ``hri calibrate --help`` and completion
#: import no library code; tests/cli/test_cli_main.py checks them.
PROTOCOL = "thesis-4.1.1"
PROTOCOL_POINTS = 10
PROTOCOL_NOISE = 0.05
PROTOCOL_ITERATIONS = 50
SOLVER_NAMES = ("robust", "closed-form", "newton")
RGB_TOPIC = "/camera/rgb/image_raw"
TARGET_TOPIC = "/calibration/target"


def _camera(c: cfg.CameraConfig) -> PinholeCamera:
    from hri_tools.geometry.camera import PinholeCamera

    return PinholeCamera(c.width, c.height, c.fx, c.fy, c.cx, c.cy)


def _noise(c: cfg.Config) -> NoiseModel:
    from hri_tools.calibration.noise import NoiseModel

    return NoiseModel(depth_a=c.sensor.noise_a, depth_b=c.sensor.noise_b)


def _render_solution(d: dict[str, Any]) -> None:
    t = Table(title=f"Camera extrinsics ({d['solver']})")
    t.add_column("quantity", no_wrap=True)
    t.add_column("T_bc (RGB)", justify="right", no_wrap=True)
    t.add_column("T_bd (depth)", justify="right", no_wrap=True)
    bc, bd = d["T_bc"], d["T_bd"]
    for k, axis in enumerate("xyz"):
        t.add_row(f"{axis} (m)", f"{bc['translation'][k]:+.4f}", f"{bd['translation'][k]:+.4f}")
    for k, name in enumerate(("φ_z", "φ_y", "φ_x")):
        t.add_row(f"{name} (°)", f"{np.degrees(bc['euler_zyx'][k]):+.3f}",
                  f"{np.degrees(bd['euler_zyx'][k]):+.3f}")
    if "sigma_position_mm" in bc:
        for k, axis in enumerate("xyz"):
            t.add_row(f"1σ {axis} (mm)", f"{bc['sigma_position_mm'][k]:.2f}",
                      f"{bd['sigma_position_mm'][k]:.2f}")
        for k, axis in enumerate("xyz"):
            t.add_row(f"1σ rot {axis} (°)", f"{bc['sigma_rotation_deg'][k]:.3f}",
                      f"{bd['sigma_rotation_deg'][k]:.3f}")
    console.print(t)
    status = "converged" if d["converged"] else "[red]NOT converged[/red]"
    console.print(f"{d['n_inliers']}/{d['n_observations']} observations used, RMS residual "
                  f"{d['rms_mm']:.2f} mm; {status} ({d['message']})")
    if d["rejected"]:
        console.print(f"rejected: {', '.join(d['rejected'][:30])}"
                      + (" …" if len(d["rejected"]) > 30 else ""))


def _run_protocol(trials: int, seed: int, points: int, noise: float, iterations: int,
                  beta: float, as_json: bool, plot: str | None) -> None:
    from hri_tools.atomic import write_bytes
    from hri_tools.calibration import plots, protocol
    from hri_tools.calibration.errors import CalibrationError

    try:
        if as_json:
            res = protocol.run_protocol(trials, seed, points=points, noise=noise,
                                        iterations=iterations, beta=beta)
        else:
            with Progress(TextColumn("thesis-4.1.1"), BarColumn(), MofNCompleteColumn(),
                          console=err_console, transient=True) as bar:
                task = bar.add_task("trials", total=trials)
                res = protocol.run_protocol(
                    trials, seed, points=points, noise=noise, iterations=iterations, beta=beta,
                    progress=lambda done, total: bar.update(task, completed=done))
    except ValueError as exc:
        raise CalibrationError(f"--protocol: {exc}") from None
    if plot:
        write_bytes(plot, plots.protocol_png(res))
    if as_json:
        emit_json(protocol.to_dict(res))
        return
    t = Table(title=f"Remote calibration simulation (§4.1.1): {trials} trials, seed {seed}, "
                    f"{points} points, noise ±{100 * noise:g}%, {iterations} Newton iterations",
              box=box.SIMPLE_HEAD, pad_edge=False, padding=(0, 1, 0, 0))
    for col in ("solver", "Δp med", "Δp p90", "Δφ med", "Δφ p90", "ang med", "fail", "unconv"):
        t.add_column(col, justify="left" if col == "solver" else "right", no_wrap=True)
    for s in res.stats:
        t.add_row(s.solver, f"{s.position_median:.3f}", f"{s.position_p90:.3f}",
                  f"{s.euler_median:.3f}", f"{s.euler_p90:.3f}", f"{s.rotation_median:.3f}",
                  str(s.failures), str(s.not_converged))
    t.add_row("dissertation", "0.032", "—", "0.011", "—", "—", "—", "—",
              style="italic")
    console.print(t)
    pct = res.reported_percentile()
    console.print(f"The dissertation's run sits at percentile {pct['position']:.0f} of "
                  f"Newton's position errors and percentile {pct['orientation']:.0f} of its "
                  "orientation errors over these trials (Fig. 4.2, error against iteration: "
                  "--plot).")
    console.print("Δp: ‖p̂ − p‖ (m); Δφ: ‖φ̂ − φ‖ of the Euler ZYX angles (rad), as in the "
                  "dissertation; ang: geodesic ‖log(R̂ Rᵀ)‖ (rad); median and 90th "
                  "percentile over the trials that did not fail (fail: non-finite or gross "
                  "error; unconv: not converged). Noise model: docs/calibration.md.")


MODEL_NAMES = {"depth": "depth image", "position": "logged",
               "area-exact": "area exact", "area-printed": "area (4.4)"}


def _model_key(lo: LogObservations) -> str:
    return f"area-{lo.area_model}" if lo.depth_from == "area" else lo.depth_from


def _comparison_models(lo: LogObservations) -> dict[str, Observations]:
    """The chosen positions first, then the area models on the same frames."""
    key = _model_key(lo)
    models = {key: lo.observations}
    for am in ("exact", "printed"):
        if f"area-{am}" != key and lo.has_areas:
            models[f"area-{am}"] = lo.area_observations(am)
    return models


def _render_log(lo: LogObservations) -> None:
    t = Table(title=f"Calibration log {lo.observations.source}", show_header=False,
              box=box.SIMPLE, pad_edge=False)
    t.add_column("what", style="bold", no_wrap=True)
    t.add_column("value")
    what = "RGB frames" if lo.kind == "images" else "logged detections"
    t.add_row("source", f"{lo.frames} {what} on {lo.topic}")
    rej = ", ".join(f"{k} {v}" for k, v in lo.rejections.items()) or "none"
    t.add_row("usable", f"{lo.usable} (rejected: {rej})")
    model = MODEL_NAMES[_model_key(lo)]
    t.add_row("camera-frame position", model)
    t.add_row("RGB intrinsics", lo.rgb_camera_source)
    t.add_row("T_cd", lo.t_cd_source)
    t.add_row("ground truth", lo.truth.source if lo.truth else "none in the log")
    console.print(t)
    for w in lo.warnings:
        console.print(f"[yellow]warning:[/yellow] {w}")


def _render_truth(rows: list[TruthError], chosen: TruthError) -> None:
    t = Table(title="Against the log's ground truth (same frames)", box=box.SIMPLE_HEAD,
              pad_edge=False, padding=(0, 1, 0, 0))
    for col in ("p_c from", "solver", "Δp mm", "Δrot °", "1σp mm", "1σrot °", "used",
                "RMS mm"):
        t.add_column(col, justify="left" if col in ("p_c from", "solver") else "right",
                     no_wrap=True)
    for r in rows:
        mark = r is chosen
        sig_p = f"{r.sigma.position_total_mm:.2f}" if r.sigma else "—"
        sig_r = f"{r.sigma.rotation_total_deg:.3f}" if r.sigma else "—"
        t.add_row(MODEL_NAMES.get(r.model, r.model), r.solver + (" ◀" if mark else ""),
                  f"{r.position_mm:.2f}", f"{r.rotation_deg:.3f}", sig_p, sig_r,
                  f"{r.n_inliers}/{r.n_observations}", f"{r.rms_mm:.2f}",
                  style="bold" if mark else None)
    console.print(t)
    console.print("Δp: ‖p̂ − p‖ of T_bc (of T_bd: in --json); Δrot: geodesic ‖log(R̂ Rᵀ)‖; "
                  "1σ: √trace of the covariance blocks; ◀: the estimate above.")


def _load_log(log: str, c: cfg.Config, opt: LogOptions, as_json: bool) -> LogObservations:
    from hri_tools.calibration.log_source import observations_from_log
    from hri_tools.robot import load_robot

    robot = load_robot(c.robot)
    if as_json:
        return observations_from_log(log, robot, opt)
    with Progress(TextColumn("reading images"), BarColumn(), MofNCompleteColumn(),
                  console=err_console, transient=True) as bar:
        task = bar.add_task("images", total=None)
        return observations_from_log(
            log, robot, opt,
            progress=lambda done, total: bar.update(task, completed=done, total=total))


def _print_lens_note(log: str, lo: LogObservations) -> None:
    """The library's lens note (pixels of the depth camera without a ray, when the depth
    image was read), one line on stderr as ``hri filter`` and ``hri replay`` print it."""
    if lo.lens_note:
        err_console.print(f"hri: warning: {log}: {lo.lens_note}", markup=False,
                          highlight=False, soft_wrap=True)


@click.command()
@writes_outputs(inputs=("log", "obs_path", "config_path"),
                files=("output", "save_observations", "plot"))
@click.argument("log", required=False, type=click.Path(dir_okay=False))
@click.option("--protocol", "protocol_name", type=click.Choice([PROTOCOL]), default=None,
              help="Run the dissertation's simulation instead of calibrating.")
@click.option("--trials", type=int, default=100, show_default=True, help="Protocol trials.")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Protocol seed.")
@click.option("--points", type=int, default=PROTOCOL_POINTS, show_default=True,
              help="Protocol: calibration points per trial.")
@click.option("--noise", type=NON_NEGATIVE, default=PROTOCOL_NOISE, show_default=True,
              help="Protocol: relative noise bound ε.")
@click.option("--observations", "obs_path", type=click.Path(dir_okay=False), default=None,
              help="CSV or JSON file of observations (see docs/calibration.md).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Write the extrinsics here (.yaml, .yml or .json).")
@click.option("--solver", type=click.Choice(SOLVER_NAMES), default="robust", show_default=True)
@click.option("--newton-start", default=None,
              help="Newton start x,y,z,φ_z,φ_y,φ_x (m, rad); default zeros.")
@click.option("--beta", type=POSITIVE, default=1.0, show_default=True, help="Newton step β.")
@click.option("--iterations", type=int, default=PROTOCOL_ITERATIONS, show_default=True,
              help="Newton iterations.")
@click.option("--area-model", type=click.Choice(["exact", "printed"]), default="exact",
              show_default=True, help="Depth from area: exact sphere silhouette or (4.4).")
@click.option("--reference-area", type=POSITIVE, default=None,
              help="(4.4) reference area a_v0 (px²); with --reference-depth.")
@click.option("--reference-depth", type=POSITIVE, default=None,
              help="(4.4) reference depth z_c0 (m).")
@click.option("--depth-from", type=click.Choice(["area", "depth"]), default=None,
              help="Logs: target depth from its area or the depth image (default: depth "
                   "when a depth image is logged).")
@click.option("--use-detections", is_flag=True,
              help=f"Logs: use the logged {TARGET_TOPIC} detections even when RGB images "
                   "are logged.")
@click.option("--tolerance-ms", type=NON_NEGATIVE, default=20.0, show_default=True,
              help="Logs: joint states must lie within this of each image stamp, both sides.")
@click.option("--sync-ms", type=NON_NEGATIVE, default=20.0, show_default=True,
              help="Logs: the depth image nearest each RGB stamp, at most this far.")
@click.option("--save-observations", type=click.Path(dir_okay=False), default=None,
              help="Also write the usable observations (p_b, p_c) as CSV.")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="YAML configuration merged over the defaults.")
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Write a PNG (residuals per observation, or protocol errors).")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of tables.")
@topic_options(rgb=True)
def calibrate(log: str | None, protocol_name: str | None, trials: int, seed: int, points: int,
              noise: float, obs_path: str | None, output: str | None, solver: str,
              newton_start: str | None, beta: float, iterations: int, area_model: str,
              reference_area: float | None, reference_depth: float | None,
              depth_from: str | None, use_detections: bool,
              tolerance_ms: float, sync_ms: float, save_observations: str | None,
              config_path: str | None, plot: str | None, as_json: bool,
              topics: dict[str, Any]) -> None:
    """Estimate the camera pose T_bc and the depth sensor pose T_bd = T_bc T_cd.

    Give exactly one of LOG (an MCAP calibration log), --observations FILE or
    --protocol thesis-4.1.1.
    """
    from hri_tools.atomic import write_bytes
    from hri_tools.calibration import extrinsics as ext_mod
    from hri_tools.calibration import plots, report
    from hri_tools.calibration.depth_models import AreaReference
    from hri_tools.calibration.errors import CalibrationError
    from hri_tools.calibration.evaluation import compare
    from hri_tools.calibration.log_source import LogOptions
    from hri_tools.calibration.observations import load_observations, save_observations_csv
    from hri_tools.calibration.solvers import solve
    from hri_tools.frames.topics import topics_from_config
    from hri_tools.robot import load_robot

    sources = [s for s in (log, obs_path, protocol_name) if s]
    if len(sources) != 1:
        raise click.UsageError("give exactly one of LOG, --observations or --protocol")
    if iterations < 1:
        raise click.BadParameter("must be ≥ 1", param_hint="--iterations")
    if beta <= 0:
        raise click.BadParameter("must be > 0", param_hint="--beta")
    for name, value in (("--tolerance-ms", tolerance_ms), ("--sync-ms", sync_ms)):
        if not value >= 0:
            raise click.BadParameter("must be ≥ 0", param_hint=name)
    if protocol_name:
        _run_protocol(trials, seed, points, noise, iterations, beta, as_json, plot)
        return
    c = cfg.load(config_path)
    x0 = None
    if newton_start is not None:
        x0 = parse_floats(newton_start, "--newton-start")
        if len(x0) != 6:
            raise CalibrationError("--newton-start: expected 6 numbers x,y,z,φ_z,φ_y,φ_x")
    if (reference_area is None) != (reference_depth is None):
        raise CalibrationError("--reference-area and --reference-depth go together")
    reference = None
    if reference_area is not None and reference_depth is not None:
        if reference_area <= 0 or reference_depth <= 0:
            raise CalibrationError("--reference-area and --reference-depth must be positive")
        reference = AreaReference(reference_area, reference_depth)
        area_model = "printed"
    lo: LogObservations | None = None
    T_cd = ext_mod.t_cd_from_offset(c.sensor.t_cd)
    if log:
        tp = topics_from_config(c.topics).overridden(**topics)
        opt = LogOptions(rgb_topic=tp.rgb, depth_topic=tp.depth, joints_topic=tp.joints,
                         rgb_info_topic=tp.rgb_info, depth_info_topic=tp.depth_info,
                         depth_scale=tp.depth_scale, use_detections=use_detections,
                         depth_from=depth_from, area_model=area_model, reference=reference,
                         tolerance_ns=round(tolerance_ms * 1e6),
                         depth_sync_ns=round(sync_ms * 1e6),
                         target_link=c.robot.target_link, radius=c.robot.target_radius,
                         t_cd=tuple(c.sensor.t_cd), rgb_camera=_camera(c.sensor.rgb),
                         noise=_noise(c))
        lo = _load_log(log, c, opt, as_json)
        _print_lens_note(log, lo)
        obs, T_cd = lo.observations, lo.T_cd
    else:
        if depth_from is not None:
            raise CalibrationError("--depth-from applies to logs (give LOG)")
        assert obs_path is not None
        obs = load_observations(obs_path, robot=load_robot(c.robot),
                                target_link=c.robot.target_link, camera=_camera(c.sensor.rgb),
                                radius=c.robot.target_radius, reference=reference,
                                area_model=area_model, noise_model=_noise(c))
    if save_observations:
        save_observations_csv(save_observations, obs)
    sol = solve(obs, solver, newton_start=x0, beta=beta, iterations=iterations)
    if not sol.finite:
        raise CalibrationError(f"{obs.source}: solver {solver} gave no finite estimate "
                               f"({sol.message})")
    ext = ext_mod.from_solution(sol.R, sol.p, T_cd, sol.covariance, solver=sol.solver,
                                rms_mm=sol.rms_mm, n_observations=len(obs),
                                n_inliers=int(sol.inliers.sum()), source=obs.source)
    rows: list[TruthError] = []
    chosen: TruthError | None = None
    if lo is not None and lo.truth is not None:
        rows = compare(_comparison_models(lo), lo.truth.T_bc, lo.T_cd, newton_start=x0,
                       beta=beta, iterations=iterations)
        chosen = next(r for r in rows if r.model == _model_key(lo) and r.solver == solver)
    if output:
        ext_mod.save_extrinsics(output, ext)
    if plot:
        title = ""
        if chosen is not None:
            title = (f"{sol.solver}, {MODEL_NAMES[chosen.model]}: RMS {sol.rms_mm:.2f} mm, "
                     f"{int((~sol.inliers).sum())} rejected (red); vs truth "
                     f"{chosen.position_mm:.2f} mm, {chosen.rotation_deg:.3f}°")
        write_bytes(plot, plots.residuals_png(sol, obs.labels, title,
                                              stamps=obs.stamps if lo is not None else None))
    d = report.result_dict(sol, ext, obs)
    if lo is not None:
        d["log"] = report.log_dict(lo)
        if lo.lens_note:
            d["log"]["warnings"].append(lo.lens_note)
        d["ground_truth"] = None if chosen is None else report.truth_dict(chosen, rows)
    if output:
        d["output"] = output
    if as_json:
        emit_json(d)
        return
    if lo is not None:
        _render_log(lo)
    _render_solution(d)
    if chosen is not None:
        _render_truth(rows, chosen)
    if output:
        console.print(f"wrote {output}")
