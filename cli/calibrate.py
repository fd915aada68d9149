"""``hri calibrate``: remote camera calibration (§4.1) from observations, a log, or the
dissertation's simulation protocol."""

from __future__ import annotations

from typing import Any

import click
import numpy as np
from rich import box
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
from rich.table import Table

from cli.common import console, emit_json, err_console, parse_floats
from hri_tools import config as cfg
from hri_tools.atomic import write_bytes
from hri_tools.calibration import extrinsics as ext_mod
from hri_tools.calibration import plots, protocol
from hri_tools.calibration.covariance import sigmas
from hri_tools.calibration.depth_models import AreaReference
from hri_tools.calibration.errors import CalibrationError
from hri_tools.calibration.noise import NoiseModel
from hri_tools.calibration.observations import Observations, load_observations
from hri_tools.calibration.solution import Solution
from hri_tools.calibration.solvers import SOLVER_NAMES, solve
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import matrix_to_euler_zyx
from hri_tools.robot import load_robot


def _camera(c: cfg.CameraConfig) -> PinholeCamera:
    return PinholeCamera(c.width, c.height, c.fx, c.fy, c.cx, c.cy)


def _noise(c: cfg.Config) -> NoiseModel:
    return NoiseModel(depth_a=c.sensor.noise_a, depth_b=c.sensor.noise_b)


def _pose_dict(T: np.ndarray) -> dict[str, Any]:
    return {"translation": T[:3, 3], "euler_zyx": matrix_to_euler_zyx(T[:3, :3]),
            "matrix": T}


def _result_dict(sol: Solution, ext: ext_mod.Extrinsics, obs: Observations) -> dict[str, Any]:
    d: dict[str, Any] = {
        "solver": sol.solver, "converged": sol.converged, "iterations": sol.iterations,
        "message": sol.message, "n_observations": len(obs),
        "n_inliers": int(sol.inliers.sum()),
        "rejected": [obs.labels[i] for i in np.nonzero(~sol.inliers)[0]],
        "rms_mm": sol.rms_mm,
        "T_bc": _pose_dict(ext.T_bc), "T_bd": _pose_dict(ext.T_bd),
        "residuals_mm": [{"label": obs.labels[i], "f": 1000.0 * sol.residuals[i],
                          "norm": float(1000.0 * np.linalg.norm(sol.residuals[i])),
                          "inlier": bool(sol.inliers[i])} for i in range(len(obs))],
    }
    if sol.covariance is not None:
        for key, cov in (("T_bc", sol.covariance), ("T_bd", ext.covariance_bd)):
            s = sigmas(cov)
            d[key]["sigma_position_mm"] = s.position_mm
            d[key]["sigma_rotation_deg"] = s.rotation_deg
    return d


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
    console.print("Δp: ‖p̂ − p‖ (m); Δφ: ‖φ̂ − φ‖ of the Euler ZYX angles (rad), as in the "
                  "dissertation; ang: geodesic ‖log(R̂ Rᵀ)‖ (rad); median and 90th "
                  "percentile over the trials that did not fail (fail: non-finite or gross "
                  "error; unconv: not converged). Noise model: docs/calibration.md.")


@click.command()
@click.argument("log", required=False, type=click.Path(dir_okay=False))
@click.option("--protocol", "protocol_name", type=click.Choice([protocol.NAME]), default=None,
              help="Run the dissertation's simulation instead of calibrating.")
@click.option("--trials", type=int, default=100, show_default=True, help="Protocol trials.")
@click.option("--seed", type=int, default=0, show_default=True, help="Protocol seed.")
@click.option("--points", type=int, default=protocol.POINTS, show_default=True,
              help="Protocol: calibration points per trial.")
@click.option("--noise", type=float, default=protocol.NOISE, show_default=True,
              help="Protocol: relative noise bound ε.")
@click.option("--observations", "obs_path", type=click.Path(dir_okay=False), default=None,
              help="CSV or JSON file of observations (see docs/calibration.md).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Write the extrinsics here (.yaml, .yml or .json).")
@click.option("--solver", type=click.Choice(SOLVER_NAMES), default="robust", show_default=True)
@click.option("--newton-start", default=None,
              help="Newton start x,y,z,φ_z,φ_y,φ_x (m, rad); default zeros.")
@click.option("--beta", type=float, default=1.0, show_default=True, help="Newton step β.")
@click.option("--iterations", type=int, default=protocol.ITERATIONS, show_default=True,
              help="Newton iterations.")
@click.option("--area-model", type=click.Choice(["exact", "printed"]), default="exact",
              show_default=True, help="Depth from area: exact sphere silhouette or (4.4).")
@click.option("--reference-area", type=float, default=None,
              help="(4.4) reference area a_v0 (px²); with --reference-depth.")
@click.option("--reference-depth", type=float, default=None,
              help="(4.4) reference depth z_c0 (m).")
@click.option("--depth-from", type=click.Choice(["area", "depth"]), default=None,
              help="Logs: target depth from its area or the depth image (default: depth).")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="YAML configuration merged over the defaults.")
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Write a PNG (residuals per observation, or protocol errors).")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of tables.")
def calibrate(log: str | None, protocol_name: str | None, trials: int, seed: int, points: int,
              noise: float, obs_path: str | None, output: str | None, solver: str,
              newton_start: str | None, beta: float, iterations: int, area_model: str,
              reference_area: float | None, reference_depth: float | None,
              depth_from: str | None, config_path: str | None, plot: str | None,
              as_json: bool) -> None:
    """Estimate the camera pose T_bc and the depth sensor pose T_bd = T_bc T_cd.

    Give exactly one of LOG, --observations FILE or --protocol thesis-4.1.1.
    """
    sources = [s for s in (log, obs_path, protocol_name) if s]
    if len(sources) != 1:
        raise click.UsageError("give exactly one of LOG, --observations or --protocol")
    if iterations < 1:
        raise click.BadParameter("must be ≥ 1", param_hint="--iterations")
    if beta <= 0:
        raise click.BadParameter("must be > 0", param_hint="--beta")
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
    if log:
        obs = _observations_from_log(log, c, depth_from, area_model, reference)
    else:
        assert obs_path is not None
        obs = load_observations(obs_path, robot=load_robot(c.robot),
                                target_link=c.robot.target_link, camera=_camera(c.sensor.rgb),
                                radius=c.robot.target_radius, reference=reference,
                                area_model=area_model, noise_model=_noise(c))
    sol = solve(obs, solver, newton_start=x0, beta=beta, iterations=iterations)
    if not sol.finite:
        raise CalibrationError(f"{obs.source}: solver {solver} gave no finite estimate "
                               f"({sol.message})")
    ext = ext_mod.from_solution(sol.R, sol.p, ext_mod.t_cd_from_offset(c.sensor.t_cd),
                                sol.covariance, solver=sol.solver, rms_mm=sol.rms_mm,
                                n_observations=len(obs), n_inliers=int(sol.inliers.sum()),
                                source=obs.source)
    if output:
        ext_mod.save_extrinsics(output, ext)
    if plot:
        write_bytes(plot, plots.residuals_png(sol, obs.labels))
    d = _result_dict(sol, ext, obs)
    if output:
        d["output"] = output
    if as_json:
        emit_json(d)
        return
    _render_solution(d)
    if output:
        console.print(f"wrote {output}")


def _observations_from_log(log: str, c: cfg.Config, depth_from: str | None, area_model: str,
                           reference: AreaReference | None) -> Observations:
    try:
        from hri_tools.calibration import log_source
    except ImportError:
        raise CalibrationError(f"{log}: reading calibration logs is not available yet "
                               "(use --observations)") from None
    return log_source.observations_from_log(log, c, depth_from=depth_from,
                                            area_model=area_model, reference=reference)


COMMANDS = [calibrate]
