"""The replay's figure set (:data:`NAMES`): the end-effector position and its
reference, the tracking errors, the distances to obstacles with their thresholds
and the with-minus-without difference, the Cartesian and the joint control
(:mod:`figure_panels`, shared with ``hri simulate``), and the robot among the
cloud at the closest approach (:mod:`snapshot_figure`).

One or more runs (with / without avoidance, or the filter methods) share each
figure. Times are seconds from the log's first joint state (the clock of
``--start`` and ``--end``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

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

    from hri_tools.replay.run import ReplayRun

Array = NDArray[np.float64]

#: The figure files of a replay, in the order :func:`plot_replay` writes them.
NAMES = ("ee_position", "errors", "distances", "cartesian_control", "joint_control",
         "snapshot")


def replay_time(run: ReplayRun, t: Array) -> Array:
    """Times ``t`` (s, the replay's clock) as seconds from the log's first joint
    state, the clock of ``--start`` and ``--end``."""
    return np.asarray(t, dtype=float) - run.t0 + (run.options.start or 0.0)


def no_obstacle_message(run: ReplayRun) -> str:
    """What a distance figure says when the run saw no obstacle."""
    if run.options.start is not None or run.options.end is not None:
        return "no obstacle in this time range"
    return "no obstacle in this log"


def chain_joint_names(run: ReplayRun) -> tuple[str, ...]:
    """The names of the controlled chain's joints, in the order of ``u``."""
    from hri_tools.robot import load_robot

    return load_robot(run.robot).chain(run.chain).joint_names


def figure_run(run: ReplayRun, joint_names: tuple[str, ...] | None = None) -> FigureRun:
    """What the figures need of a replay run (ground truth: the whole robot's
    collision geometry to the obstacles')."""
    return FigureRun(
        label=run.label, t=replay_time(run, run.records["t"]), records=run.records,
        truth_t=replay_time(run, run.truth_t), truth_min=run.truth_min_robot,
        truth_what="robot to obstacle surfaces", segment_radii=run.segment_radii,
        rho=run.rho, eta_lim=run.eta_lim, v_max=run.v_max,
        joint_names=joint_names if joint_names is not None else chain_joint_names(run),
        no_obstacle=no_obstacle_message(run))


def _builders() -> dict[str, Callable[[Sequence[FigureRun], Sequence[ReplayRun]], Figure]]:
    from hri_tools.replay.snapshot_figure import snapshot_figure

    return {"ee_position": lambda fr, _: ee_position_figure(fr),
            "errors": lambda fr, _: errors_figure(fr),
            "distances": lambda fr, _: distances_figure(fr),
            "cartesian_control": lambda fr, _: cartesian_figure(fr),
            "joint_control": lambda fr, _: joints_figure(fr),
            "snapshot": lambda _, runs: snapshot_figure(runs)}


def replay_figures(runs: Sequence[ReplayRun], names: Sequence[str] = NAMES, *,
                   joint_names: tuple[str, ...] | None = None) -> dict[str, Figure]:
    """The figures ``names`` (of :data:`NAMES`) for ``runs``, by name, in
    :data:`NAMES` order; ``joint_names``: the chain's (default: from the robot)."""
    builders = _builders()
    names_u = joint_names if joint_names is not None else chain_joint_names(runs[0])
    fr = [figure_run(r, names_u) for r in runs]
    return {n: builders[n](fr, runs) for n in NAMES if n in names}


def plot_replay(runs: Sequence[ReplayRun], out_dir: str | Path, *, fmt: str = "png",
                names: Sequence[str] = NAMES, joint_names: tuple[str, ...] | None = None
                ) -> list[Path]:
    """Write the figures ``names`` for ``runs`` into ``out_dir`` as ``NAME.fmt``
    (``fmt``: png, svg or pdf), one at a time; returns the paths."""
    from hri_tools.plotting import check_format

    check_format(fmt)
    return [fs.save(fig, out_dir, name, fmt) for name, fig in
            replay_figures(runs, names, joint_names=joint_names).items()]
