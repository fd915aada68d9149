"""The figures ``hri replay`` and ``hri simulate`` share, built from
:class:`FigureRun` (what a figure needs of a replay or a simulation run): the
end-effector position and its reference, the tracking errors, the distances to
obstacles with their thresholds and the first-minus-second difference, the
Cartesian command and the joint velocities.

Each run keeps its colour and line style (:mod:`figure_style`); the intervals
where a run regulates (§3.4: tracking suspended while an obstacle is within ρ of
the end effector) are shaded in its colour. Each function returns a matplotlib
Figure (for tests to inspect); :func:`figure_style.save` writes it."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hri_tools.replay import figure_style as fs

if TYPE_CHECKING:  # matplotlib loads only when a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

Array = NDArray[np.float64]

T_LABEL = "t (s)"
NO_CYCLES = "no control cycle in this time range"
JOINT_LEGEND_COLUMNS = 5


@dataclass(frozen=True)
class FigureRun:
    """One run as the figures see it.

    ``t``: each cycle's time (s, the clock shown on the axes); ``records``: the
    stacked cycle records (:func:`hri_tools.control.record.stack`: ``p``, ``p_d``,
    ``e_p``, ``e_o``, ``v_p``, ``v_o``, ``f_r``, ``u``, ``d_ee``, ``eta``,
    ``regulating``; base frame, m, rad, s); ``truth_t`` (s, same clock) and
    ``truth_min`` (m): the true minimum distance, ``truth_what`` what it measures;
    ``segment_radii`` (m) of the columns of ``eta``; ``rho``, ``eta_lim`` (m) and
    ``v_max`` (m/s) of the controller; ``joint_names``: the columns of ``u``;
    ``no_obstacle``: what a distance figure says when the run saw none."""

    label: str
    t: Array
    records: dict[str, np.ndarray]
    truth_t: Array
    truth_min: Array
    truth_what: str
    segment_radii: Array
    rho: float
    eta_lim: float
    v_max: float
    joint_names: tuple[str, ...]
    no_obstacle: str = "no obstacle in this log"

    @property
    def cycles(self) -> int:
        """Number of control cycles."""
        return len(self.t)

    def clearance(self) -> Array:
        """min over the link segments of η − r (m): the links' clearance to the
        obstacle points (inf with none)."""
        eta = self.records["eta"]
        if eta.size == 0:
            return np.full(self.cycles, np.inf)
        return np.min(eta - self.segment_radii[None, :], axis=1)

    def headline(self) -> tuple[Array, Array, str]:
        """(t in s, distance in m, what it is): the true distance when the run has
        ground truth, else the links' clearance as the controller measured it."""
        if self.truth_t.size and np.isfinite(self.truth_min).any():
            return self.truth_t, self.truth_min, self.truth_what
        return self.t, self.clearance(), "link clearance, controller"


def _styles(runs: Sequence[FigureRun]) -> list[fs.RunStyle]:
    return fs.run_styles([r.label for r in runs])


def _shade_all(ax: Axes, runs: Sequence[FigureRun], styles: Sequence[fs.RunStyle],
               label: bool) -> None:
    """Each run's regulation intervals in its colour; in grey, once, when every run
    regulates over the same intervals."""
    spans = [fs.intervals(r.t, r.records["regulating"]) if r.cycles else [] for r in runs]
    if len(runs) > 1 and spans[0] and all(s == spans[0] for s in spans):
        both = "both runs" if len(runs) == 2 else "every run"
        fs.shade(ax, spans[0], fs.RunStyle(fs.SHADE_COLOUR, "-", both), label=label)
        return
    for sp, rs in zip(spans, styles, strict=True):
        fs.shade(ax, sp, rs, label=label)


def _empty(fig: Figure, axes: Sequence[Axes], message: str, ylabel: str) -> Figure:
    for ax in axes:
        fs.no_data(ax, message)
        ax.set_ylabel(ylabel)
    axes[-1].set_xlabel(T_LABEL)
    return fig


def ee_position_figure(runs: Sequence[FigureRun], title: str = "") -> Figure:
    """x, y, z of the end effector (m, base frame) per run, and the first run's
    reference p_d."""
    styles = _styles(runs)
    with fs.style():
        fig, axes = fs.figure(3, 1, height=5.2, margins=fs.Margins(top=0.34, hspace=0.14))
        axes = axes[:, 0]
        fs.suptitle(fig, f"{title}End-effector position p and reference p_d (base frame)")
        if not any(r.cycles for r in runs):
            return _empty(fig, axes, NO_CYCLES, "position (m)")
        for i, ax in enumerate(axes):
            _shade_all(ax, runs, styles, label=i == 0)
            for r, rs in zip(runs, styles, strict=True):
                fs.plot(ax, r.t, r.records["p"][:, i], color=rs.color, ls=rs.ls,
                        label=f"p ({rs.label})")
            fs.plot(ax, runs[0].t, runs[0].records["p_d"][:, i], color="k", lw=0.7,
                    ls=(0, (1, 1.5)), label="reference p_d")
            ax.set_ylabel(f"{'xyz'[i]} (m)")
        axes[-1].set_xlabel(T_LABEL)
        fs.legend(axes[0], ncol=3, loc="best")
    return fig


def errors_figure(runs: Sequence[FigureRun], title: str = "") -> Figure:
    """‖e_p‖ (mm) and the orientation error's rotation angle θ = 2 asin‖e_o‖
    (mrad or rad) per run; a position task says it has no orientation error."""
    styles = _styles(runs)
    with fs.style():
        fig, axes = fs.figure(2, 1, height=4.0, margins=fs.Margins())
        axes = axes[:, 0]
        fs.suptitle(fig, f"{title}Tracking errors")
        if not any(r.cycles for r in runs):
            return _empty(fig, axes, NO_CYCLES, "error (m)")
        theta = [fs.rotation_angle(r.records["e_o"]) for r in runs]
        scale, unit = fs.angle_scale(np.concatenate(theta))
        pose = any(np.any(v > 0) for v in theta)
        for k, ax in enumerate(axes):
            _shade_all(ax, runs, styles, label=k == 0)
        for r, rs, th in zip(runs, styles, theta, strict=True):
            fs.plot(axes[0], r.t, np.linalg.norm(r.records["e_p"], axis=1) * 1e3,
                    color=rs.color, ls=rs.ls, label=rs.label)
            if pose:
                fs.plot(axes[1], r.t, th * scale, color=rs.color, ls=rs.ls, label=rs.label)
        axes[0].set_ylabel("‖e_p‖ (mm)")
        axes[0].set_title("Position error", loc="left")
        axes[1].set_ylabel(f"θ ({unit})")
        axes[1].set_title("Orientation error: θ = 2 asin‖e_o‖, the rotation between the "
                          "pose and its reference", loc="left")
        if not pose:
            fs.no_data(axes[1], "position task: no orientation error", keep_x=True)
        axes[1].set_xlabel(T_LABEL)
        fs.legend(axes[0], ncol=2, loc="best")
    return fig


def difference(a: FigureRun, b: FigureRun) -> tuple[Array, Array, str]:
    """(t in s, a − b in m, what): the headline distances of two runs at the
    instants both sampled (one plant clock: matched to the nanosecond)."""
    ta, da, what = a.headline()
    tb, db, what_b = b.headline()
    if what != what_b:  # one run without ground truth: compare the controller's view
        ta, da, tb, db = a.t, a.clearance(), b.t, b.clearance()
        what = "link clearance, controller"
    _, ia, ib = np.intersect1d(np.round(ta * 1e9), np.round(tb * 1e9), return_indices=True)
    return ta[ia], fs.finite(da[ia]) - fs.finite(db[ib]), what


def distances_figure(runs: Sequence[FigureRun], title: str = "", *,
                     source: str = "the cloud") -> Figure:
    """Distances per run: (a) the true distance (ground truth, when present) with
    contact at 0; (b) the end effector's to the nearest obstacle point with ρ;
    (c) the links' clearance η − r with η_lim; (d) for two or more runs, the
    first minus each other one (mm). ``source``: where the obstacle points come
    from."""
    styles = _styles(runs)
    truth = fs.has_data(*(r.truth_min for r in runs))
    seen = fs.has_data(*(r.records["d_ee"] for r in runs), *(r.clearance() for r in runs))
    with fs.style():
        if not truth and not seen:
            fig, axes = fs.figure(1, 1, height=2.4, margins=fs.Margins(top=0.34))
            fs.suptitle(fig, f"{title}Distances to obstacles")
            msg = runs[0].no_obstacle if any(r.cycles for r in runs) else NO_CYCLES
            return _empty(fig, axes[:, 0], msg, "distance (m)")
        panels = (["truth"] if truth else []) + ["ee", "links"] + (
            ["diff"] if len(runs) >= 2 else [])
        fig, axes = fs.figure(len(panels), 1, height=1.7 * len(panels) + 0.5,
                              margins=fs.Margins())
        fs.suptitle(fig, f"{title}Distances to obstacles")
        ax_of = dict(zip(panels, axes[:, 0], strict=True))
        for k, ax in enumerate(ax_of.values()):
            _shade_all(ax, runs, styles, label=k == 0)
        for r, rs in zip(runs, styles, strict=True):
            if truth and r.truth_t.size:
                fs.plot(ax_of["truth"], r.truth_t, fs.finite(r.truth_min), color=rs.color,
                        ls=rs.ls, label=rs.label)
            fs.plot(ax_of["ee"], r.t, fs.finite(r.records["d_ee"]), color=rs.color,
                    ls=rs.ls, label=rs.label)
            fs.plot(ax_of["links"], r.t, fs.finite(r.clearance()), color=rs.color,
                    ls=rs.ls, label=rs.label)
        r0 = runs[0]
        if truth:
            fs.contact(ax_of["truth"])
            ax_of["truth"].set_ylabel("true distance (m)")
            ax_of["truth"].set_title(f"Ground truth: {r0.truth_what} (the collision "
                                     "shapes' exact distance)", loc="left")
        fs.threshold(ax_of["ee"], r0.rho, f"ρ = {r0.rho:g} m (EE field, task switch)")
        fs.contact(ax_of["ee"])
        ax_of["ee"].set_ylabel("d_EE (m)")
        ax_of["ee"].set_title(f"End effector to the nearest point of {source}", loc="left")
        fs.threshold(ax_of["links"], r0.eta_lim, f"η_lim = {r0.eta_lim:g} m (link field)",
                     ls=(0, (2, 2)))
        fs.contact(ax_of["links"])
        ax_of["links"].set_ylabel("η − r (m)")
        ax_of["links"].set_title(f"Link clearance to {source}: min over the segments of "
                                 "η − link radius", loc="left")
        for name in ("truth", "ee", "links"):
            if name in ax_of:
                ax = ax_of[name]
                lo, hi = ax.get_ylim()
                ax.set_ylim(min(lo, -0.03 * hi), hi)
                fs.legend(ax, ncol=3, loc="best")
        if "diff" in ax_of:  # the first run minus each other one
            ax = ax_of["diff"]
            for r, rs in zip(runs[1:], styles[1:], strict=True):
                t, d, what = difference(runs[0], r)
                fs.plot(ax, t, d * 1e3, color="k" if len(runs) == 2 else rs.color,
                        ls="-" if len(runs) == 2 else rs.ls, lw=1.0,
                        label=f"{runs[0].label} − {r.label}")
            ax.axhline(0.0, color=fs.THRESHOLD_COLOUR, lw=0.6)
            ax.set_ylabel("difference (mm)")
            ax.set_title(f"Difference of the distances ({what})", loc="left")
            fs.legend(ax, loc="best")
        axes[-1, 0].set_xlabel(T_LABEL)
    return fig


def cartesian_figure(runs: Sequence[FigureRun], title: str = "") -> Figure:
    """‖v_p‖ and ‖f_r‖ (m/s) per run, with v_max; ‖v_o‖ (rad/s) for a pose task."""
    styles = _styles(runs)
    pose = any(np.any(r.records["v_o"] != 0) for r in runs if r.cycles)
    rows = 3 if pose else 2
    with fs.style():
        fig, axes = fs.figure(rows, 1, height=1.6 * rows + 0.5, margins=fs.Margins())
        axes = axes[:, 0]
        fs.suptitle(fig, f"{title}Cartesian control")
        if not any(r.cycles for r in runs):
            return _empty(fig, axes, NO_CYCLES, "velocity (m/s)")
        for k, ax in enumerate(axes):
            _shade_all(ax, runs, styles, label=k == 0)
        for r, rs in zip(runs, styles, strict=True):
            for ax, key in zip(axes, ("v_p", "f_r", "v_o"), strict=False):
                fs.plot(ax, r.t, np.linalg.norm(r.records[key], axis=1), color=rs.color,
                        ls=rs.ls, label=rs.label)
        fs.threshold(axes[1], runs[0].v_max, f"v_max = {runs[0].v_max:g} m/s")
        axes[0].set_ylabel("‖v_p‖ (m/s)")
        axes[0].set_title("Cartesian command v_p = K_p e_p + ṗ_d + f_r", loc="left")
        axes[1].set_ylabel("‖f_r‖ (m/s)")
        axes[1].set_title("End-effector repulsion f_r", loc="left")
        if pose:
            axes[2].set_ylabel("‖v_o‖ (rad/s)")
            axes[2].set_title("Angular command v_o", loc="left")
        for ax in axes:
            fs.legend(ax, ncol=3, loc="best")
        axes[-1].set_xlabel(T_LABEL)
    return fig


def joints_figure(runs: Sequence[FigureRun], title: str = "") -> Figure:
    """Each run's joint velocities u (rad/s), one curve per joint of the chain
    (named), one panel per run."""
    import matplotlib as mpl

    styles = _styles(runs)
    colours = mpl.colormaps["tab10"].colors
    with fs.style():
        fig, axes = fs.figure(len(runs), 1, height=1.9 * len(runs) + 0.8, sharey=True,
                              margins=fs.Margins())
        axes = axes[:, 0]
        fs.suptitle(fig, f"{title}Joint control u (3.28)")
        if not any(r.cycles for r in runs):
            return _empty(fig, axes, NO_CYCLES, "u (rad/s)")
        for ax, r, rs in zip(axes, runs, styles, strict=True):
            fs.shade(ax, fs.intervals(r.t, r.records["regulating"]), rs)
            u = r.records["u"]
            for j in range(u.shape[1]):
                name = r.joint_names[j] if j < len(r.joint_names) else f"joint {j + 1}"
                fs.plot(ax, r.t, u[:, j], color=colours[j % len(colours)], lw=0.9,
                        label=name)
            ax.set_ylabel("u (rad/s)")
            ax.set_title(f"Joint velocities u, {r.label}", loc="left")
        handles, labels = axes[0].get_legend_handles_labels()
        rows = fs.legend_rows(len(labels), JOINT_LEGEND_COLUMNS)  # room for it below the axes
        fs.place(fig, fs.Margins(bottom=fs.Margins().bottom + 0.13 * rows + 0.12))
        fig.legend(handles, labels, loc="lower center", ncol=JOINT_LEGEND_COLUMNS, fontsize=6)
        axes[-1].set_xlabel(T_LABEL)
    return fig
