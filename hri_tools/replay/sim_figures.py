"""The dissertation's figure set for a simulation (Figs. 3.8-3.37): EE position,
position error and orientation-error norm, Cartesian control, joint control,
minimum link-obstacle distance with vs without avoidance, and the tracked path
with the switch points."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hri_tools.plotting import save_png
from hri_tools.replay.simulate import SimulationRun


def _label(run: SimulationRun) -> str:
    return "with avoidance" if run.avoidance else "without avoidance"


def _columns(runs: Sequence[SimulationRun], rows: int = 1):
    import matplotlib.pyplot as plt

    # "(a) without, (b) with" as in the dissertation
    order = sorted(runs, key=lambda r: r.avoidance)
    fig, axes = plt.subplots(rows, len(order), figsize=(6.0 * len(order), 3.2 * rows + 0.6),
                             squeeze=False, sharex=True)
    return fig, axes, order


def plot_run_figures(runs: Sequence[SimulationRun], out_dir: str | Path) -> list[Path]:
    """Write the figure set for one scenario's runs (one, or with and without avoidance)."""
    import matplotlib

    matplotlib.use("Agg")

    out = Path(out_dir)
    name = runs[0].scenario
    pose = runs[0].control == "pose"
    paths = []
    xyz = ("x", "y", "z")

    fig, axes, order = _columns(runs)
    for ax, r in zip(axes[0], order, strict=True):
        t, p, pd = r.records["t"], r.records["p"], r.records["p_d"]
        for i in range(3):
            ax.plot(t, p[:, i], label=f"p_{xyz[i]}")
            ax.plot(t, pd[:, i], "--", color=f"C{i}", lw=0.8)
        ax.set_title(f"{name}: EE position, {_label(r)}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("m")
        ax.legend(fontsize=8)
    paths.append(save_png(fig, out / "ee_position.png"))

    fig, axes, order = _columns(runs, 2 if pose else 1)
    for c, r in enumerate(order):
        t = r.records["t"]
        ax = axes[0][c]
        for i, style in enumerate(("-", "--", "-.")):
            ax.plot(t, r.records["e_p"][:, i], style, label=f"e_p{xyz[i]}")
        ax.set_title(f"{name}: position error, {_label(r)}")
        ax.set_ylabel("m")
        ax.legend(fontsize=8)
        if pose:
            axes[1][c].plot(t, np.linalg.norm(r.records["e_o"], axis=1))
            axes[1][c].set_ylabel("‖e_o‖")
            axes[1][c].set_title("orientation-error norm")
        axes[-1][c].set_xlabel("t (s)")
    paths.append(save_png(fig, out / "errors.png"))

    fig, axes, order = _columns(runs, 2 if pose else 1)
    for c, r in enumerate(order):
        t = r.records["t"]
        for i in range(3):
            axes[0][c].plot(t, r.records["v_p"][:, i], label=f"v_p{xyz[i]}")
        axes[0][c].set_title(f"{name}: Cartesian control v_p, {_label(r)}")
        axes[0][c].set_ylabel("m/s")
        axes[0][c].legend(fontsize=8)
        if pose:
            for i in range(3):
                axes[1][c].plot(t, r.records["v_o"][:, i], label=f"v_o{xyz[i]}")
            axes[1][c].set_title("v_o")
            axes[1][c].set_ylabel("rad/s")
            axes[1][c].legend(fontsize=8)
        axes[-1][c].set_xlabel("t (s)")
    paths.append(save_png(fig, out / "cartesian_control.png"))

    fig, axes, order = _columns(runs)
    for ax, r in zip(axes[0], order, strict=True):
        u = r.records["u"]
        for i in range(u.shape[1]):
            ax.plot(r.records["t"], u[:, i], lw=0.9, label=f"u_{i + 1}")
        ax.set_title(f"{name}: joint control u, {_label(r)}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("rad/s")
        ax.legend(fontsize=7, ncol=4)
    paths.append(save_png(fig, out / "joint_control.png"))

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    for r in sorted(runs, key=lambda r: r.avoidance):
        eta = r.records["eta"]
        ax.plot(r.records["t"], np.min(eta, axis=1), label=f"links, {_label(r)}")
        if r.truth_t.size:
            ax.plot(r.truth_t, r.truth_min, ":", label=f"surfaces (pybullet), {_label(r)}")
    ax.set_title(f"{name}: minimum link-obstacle distance")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("m")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(save_png(fig, out / "min_distance.png"))

    if runs[0].task["type"] == "circle":
        c = runs[0].task["circle"]
        center = np.array(c["center"])
        n = np.array(c["normal"]) / np.linalg.norm(c["normal"])
        e1 = runs[0].records["p_d"][0] - center
        e1 = (e1 - (e1 @ n) * n) / np.linalg.norm(e1 - (e1 @ n) * n)
        e2 = np.cross(n, e1)
        fig, axes, order = _columns(runs)
        for ax, r in zip(axes[0], order, strict=True):
            for arr, style, lab in ((r.records["p_d"], "-", "p_d"), (r.records["p"], "--", "p")):
                rel = arr - center
                ax.plot(rel @ e1, rel @ e2, style, label=lab)
            t = r.records["t"]
            for s in r.switches:
                k = int(np.searchsorted(t, s["t"]))
                if k < len(t):
                    rel = r.records["p"][k] - center
                    ax.plot(rel @ e1, rel @ e2, "o", mfc="none", color="k", ms=8)
            ax.set_aspect("equal")
            ax.set_title(f"{name}: tracking, {_label(r)} (O = switch)")
            ax.set_xlabel("e₁ (m)")
            ax.set_ylabel("e₂ (m)")
            ax.legend(fontsize=8)
        paths.append(save_png(fig, out / "trajectory.png"))
    return paths
