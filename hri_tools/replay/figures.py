"""The replay's figure set (PNG): end-effector position and reference, errors,
distances to obstacles (cloud and ground truth), Cartesian and joint control.
One or two runs (with / without avoidance, or two methods) share each figure.

The figures have fixed margins (:data:`MARGINS`) instead of matplotlib's tight
layout, which draws each figure a second time to measure it (half the figures'
cost in ``hri replay``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hri_tools.plotting import save_png
from hri_tools.replay.run import ReplayRun

if TYPE_CHECKING:  # matplotlib loads only when a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Subplot margins (figure fractions) that fit the labels, titles and legends below.
MARGINS = {"left": 0.1, "right": 0.98, "bottom": 0.09, "top": 0.92, "hspace": 0.12}


def _save(fig: Figure, path: Path) -> Path:
    fig.subplots_adjust(**MARGINS)
    return save_png(fig, path, tight=False)


def _switch_marks(ax: Axes, run: ReplayRun) -> None:
    for s in run.switches:
        ax.axvline(float(s["t"]), color="0.6", lw=0.6, ls="--" if s["regulating"] else ":")


def plot_replay(runs: Sequence[ReplayRun], out_dir: str | Path) -> list[Path]:
    """Write the figure set for ``runs`` into ``out_dir``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = []
    styles = ("-", "--", ":")
    # 1. end-effector position and reference
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for r, ls in zip(runs, styles, strict=False):
        t, p, pd = r.records["t"], r.records["p"], r.records["p_d"]
        for i, ax in enumerate(axes):
            ax.plot(t, p[:, i], ls, label=f"p ({r.label})")
            ax.plot(t, pd[:, i], ls, color="k", lw=0.8, label=f"p_d ({r.label})")
            ax.set_ylabel("xyz"[i] + " (m)")
    axes[0].legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("End-effector position and reference")
    paths.append(_save(fig, out / "ee_position.png"))
    # 2. errors
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for r, ls in zip(runs, styles, strict=False):
        t = r.records["t"]
        axes[0].plot(t, np.linalg.norm(r.records["e_p"], axis=1) * 1e3, ls, label=r.label)
        axes[1].plot(t, np.linalg.norm(r.records["e_o"], axis=1), ls, label=r.label)
        _switch_marks(axes[0], r)
    axes[0].set_ylabel("‖e_p‖ (mm)")
    axes[1].set_ylabel("‖e_o‖ (3.17)")
    axes[1].set_xlabel("t (s)")
    axes[0].legend(fontsize=8)
    fig.suptitle("Position and orientation errors (dashed: switch to regulation)")
    paths.append(_save(fig, out / "errors.png"))
    # 3. distances
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for r, ls in zip(runs, styles, strict=False):
        t = r.records["t"]
        eta = r.records["eta"]
        if eta.size:
            clear = np.min(eta - r.segment_radii[None, :], axis=1)
            ax.plot(t, np.where(np.isfinite(clear), clear, np.nan), ls,
                    label=f"links, from the cloud ({r.label})")
        d = r.records["d_ee"]
        ax.plot(t, np.where(np.isfinite(d), d, np.nan), ls, lw=0.8,
                label=f"end effector, from the cloud ({r.label})")
        if r.truth_t.size:
            ax.plot(r.truth_t, r.truth_min_robot, ls, lw=1.6,
                    label=f"robot, ground truth ({r.label})")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("distance (m)")
    ax.legend(fontsize=7)
    ax.set_title("Minimum distance robot-obstacle")
    paths.append(_save(fig, out / "distances.png"))
    # 4. control signals
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for r, ls in zip(runs, styles, strict=False):
        t = r.records["t"]
        axes[0].plot(t, np.linalg.norm(r.records["v_p"], axis=1), ls, label=f"‖v_p‖ {r.label}")
        axes[0].plot(t, np.linalg.norm(r.records["f_r"], axis=1), ls, lw=0.8,
                     label=f"‖f_r‖ {r.label}")
    r = runs[0]
    for j in range(r.records["u"].shape[1]):
        axes[1].plot(r.records["t"], r.records["u"][:, j], lw=0.8, label=f"u{j + 1}")
    axes[0].set_ylabel("m/s")
    axes[1].set_ylabel(f"u (rad/s), {r.label}")
    axes[1].set_xlabel("t (s)")
    axes[0].legend(fontsize=7, ncol=2)
    axes[1].legend(fontsize=6, ncol=8)
    fig.suptitle("Cartesian control (3.51) and joint control (3.28)")
    paths.append(_save(fig, out / "control.png"))
    return paths
