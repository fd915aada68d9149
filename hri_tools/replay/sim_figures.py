"""The figure set of a simulation (the dissertation's Figs. 3.8-3.37), in the
style of the replay's (:mod:`figure_panels`): EE position and reference,
position and orientation errors, Cartesian control, joint control, the
distances to the point obstacles with their thresholds and the with-minus-without
difference, and for a circle the tracked path with the switch points."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hri_tools.replay import figure_style as fs
from hri_tools.replay.figure_panels import (
    FigureRun,
    cartesian_figure,
    distances_figure,
    ee_position_figure,
    errors_figure,
    joints_figure,
)

if TYPE_CHECKING:  # matplotlib loads only when a figure is drawn
    from matplotlib.figure import Figure

    from hri_tools.replay.simulate import SimulationRun

#: The figure files of a simulation (``trajectory`` for a circle task only).
NAMES = ("ee_position", "errors", "cartesian_control", "joint_control", "min_distance",
         "trajectory")

#: Switch markers, one per run.
MARKERS = ("o", "s", "^")


def run_label(run: SimulationRun) -> str:
    """"with avoidance" or "without avoidance"."""
    return "with avoidance" if run.avoidance else "without avoidance"


def figure_run(run: SimulationRun) -> FigureRun:
    """What the figures need of a simulation run (ground truth: the controlled
    chain's collision geometry to the obstacles' spheres)."""
    return FigureRun(
        label=run_label(run), t=run.records["t"], records=run.records, truth_t=run.truth_t,
        truth_min=run.truth_min, truth_what="controlled chain to obstacle surfaces",
        segment_radii=run.segment_radii, rho=run.rho, eta_lim=run.eta_lim, v_max=run.v_max,
        joint_names=run.joint_names, no_obstacle="no obstacle in this scenario")


def trajectory_figure(runs: Sequence[SimulationRun], title: str = "") -> Figure:
    """A circle task's path in the circle's plane (e₁ from the centre towards the
    first reference point, e₂ = n × e₁; m): the reference p_d, each run's p and
    where each run switched between tracking and regulation."""
    c = runs[0].task["circle"]
    center = np.array(c["center"], dtype=float)
    n = np.array(c["normal"], dtype=float) / np.linalg.norm(c["normal"])
    e1 = runs[0].records["p_d"][0] - center
    e1 = e1 - (e1 @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    styles = fs.run_styles([run_label(r) for r in runs])
    with fs.style():
        fig, axes = fs.figure(1, 1, height=4.2, width=fs.WIDTH * 0.62, sharex=False,
                              margins=fs.Margins(top=0.34))
        ax = axes[0, 0]
        rel = runs[0].records["p_d"] - center
        ax.plot(rel @ e1, rel @ e2, color="k", lw=0.7, ls=(0, (1, 1.5)), label="reference p_d")
        for i, (r, rs) in enumerate(zip(runs, styles, strict=True)):
            rel = r.records["p"] - center
            ax.plot(rel @ e1, rel @ e2, color=rs.color, ls=rs.ls, label=f"p ({rs.label})")
            t = r.records["t"]
            k = np.searchsorted(t, [s["t"] for s in r.switches])
            k = k[k < len(t)]
            if k.size:
                rel = r.records["p"][k] - center
                ax.plot(rel @ e1, rel @ e2, ls="none", marker=MARKERS[i % len(MARKERS)],
                        mfc="none", mec=rs.color,
                        ms=7, label=f"switch ({rs.label})")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("e₁ (m)")
        ax.set_ylabel("e₂ (m)")
        fs.legend(ax, loc="center", fontsize=6)
        fs.suptitle(fig, f"{title}End-effector path in the circle's plane")
    return fig


def simulation_figures(runs: Sequence[SimulationRun]) -> dict[str, Figure]:
    """Every figure of :data:`NAMES` that applies to ``runs``, by name."""
    fr = [figure_run(r) for r in runs]
    title = f"{runs[0].scenario}: "
    figs = {"ee_position": ee_position_figure(fr, title), "errors": errors_figure(fr, title),
            "cartesian_control": cartesian_figure(fr, title),
            "joint_control": joints_figure(fr, title),
            "min_distance": distances_figure(fr, title, source="the point obstacles")}
    if runs[0].task["type"] == "circle":
        figs["trajectory"] = trajectory_figure(runs, title)
    return figs


def plot_run_figures(runs: Sequence[SimulationRun], out_dir: str | Path, *,
                     fmt: str = "png") -> list[Path]:
    """Write the figure set for one scenario's runs (one, or with and without
    avoidance) into ``out_dir`` as ``NAME.fmt`` (png, svg or pdf)."""
    from hri_tools.plotting import check_format

    check_format(fmt)
    return [fs.save(fig, out_dir, name, fmt) for name, fig in
            simulation_figures(runs).items()]
