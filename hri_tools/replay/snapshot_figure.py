"""The replay's snapshot: the robot's shapes among the obstacle cloud at each
run's closest approach, seen from above (x-y) and from the side (x-z), base
frame.

The instant is the minimum of the true robot-obstacle distance when the run has
ground truth, else of the cloud's link clearance (η − r). The cloud is the one
the controller held then (the last frame processed by that instant; kept when
``replay_log(..., keep_clouds=True)``); the shapes are the robot's bounding
segments (capsules: a segment and a radius, ``robot.segments``) at the replayed
configuration of that cycle, projected orthogonally, where a capsule's shadow is
the 2-D capsule of its projected axis. The cloud point nearest a shape's surface
is joined to it."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from hri_tools.replay import figure_style as fs
from hri_tools.replay.figures import no_obstacle_message, replay_time

if TYPE_CHECKING:  # matplotlib loads only when a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from hri_tools.replay.run import ReplayRun
    from hri_tools.robot.model import Segments

Array = NDArray[np.float64]

#: (horizontal, vertical) base-frame axes of each view.
VIEWS = (("top view (x–y)", (0, 1)), ("side view (x–z)", (0, 2)))
ROBOT_GREY = "0.82"
CLOUD_COLOUR = "0.2"
PAIR_COLOUR = "#CC79A7"
#: Room for a row's two title lines above it and the x tick labels of the row above.
MARGINS = fs.Margins(top=0.68, bottom=0.45, hspace=0.82, wspace=0.8)
LEGEND_COLUMNS = 3


class Instant(NamedTuple):
    """The closest approach of a run: time (s, replay clock), distance (m), which
    distance it is, the cycle index and the processed frame index (−1: none)."""

    t: float
    distance: float
    source: str
    cycle: int
    frame: int


def closest_instant(run: ReplayRun) -> Instant | None:
    """The instant of the run's minimum distance (see the module docstring), or
    None when the run never saw an obstacle."""
    t_rec = run.records["t"]
    if len(t_rec) == 0:
        return None
    if run.truth_t.size and np.isfinite(run.truth_min_robot).any():
        k = int(np.nanargmin(fs.finite(run.truth_min_robot)))
        t, d, source = float(run.truth_t[k]), float(run.truth_min_robot[k]), "true"
    else:
        eta = run.records["eta"]
        clear = (np.min(eta - run.segment_radii[None, :], axis=1) if eta.size
                 else np.full(len(t_rec), np.inf))
        if not np.isfinite(clear).any():
            return None
        k = int(np.nanargmin(fs.finite(clear)))
        t, d, source = float(t_rec[k]), float(clear[k]), "cloud link clearance"
    cycle = min(int(np.searchsorted(t_rec, t - 1e-12)), len(t_rec) - 1)
    frame = int(np.searchsorted(np.asarray(run.frames.t), t + 1e-12, side="right")) - 1
    return Instant(t, d, source, cycle, frame)


def nearest_pair(points: Array, segs: Segments) -> tuple[Array, Array, float] | None:
    """(cloud point, the nearest capsule surface point, distance in m) over
    ``points`` (N, 3, base frame) and every capsule of ``segs``; brute force."""
    if len(points) == 0:
        return None
    a, b = segs.ends[:, 0], segs.ends[:, 1]  # (K, 3)
    ab = b - a
    L2 = np.maximum(np.einsum("kj,kj->k", ab, ab), 1e-18)
    s = np.clip(np.einsum("nkj,kj->nk", points[:, None, :] - a[None], ab) / L2, 0.0, 1.0)
    c = a[None] + s[..., None] * ab[None]  # (N, K, 3) closest axis points
    gap = np.linalg.norm(points[:, None, :] - c, axis=2)
    d = gap - segs.radii[None, :]
    n, k = np.unravel_index(int(np.argmin(d)), d.shape)
    direction = (points[n] - c[n, k]) / max(gap[n, k], 1e-12)
    return points[n], c[n, k] + segs.radii[k] * direction, float(d[n, k])


def capsule_outline(a: Array, b: Array, r: float, n: int = 16) -> Array:
    """The 2-D capsule (stadium) around the segment a-b (2-vectors, m) with radius
    ``r`` (m), as a closed polygon (2n + 2, 2)."""
    d = b - a
    phi = float(np.arctan2(d[1], d[0])) if np.hypot(*d) > 1e-12 else 0.0
    arc_b = phi + np.linspace(-np.pi / 2, np.pi / 2, n + 1)
    arc_a = phi + np.linspace(np.pi / 2, 3 * np.pi / 2, n + 1)
    pts = np.concatenate((b + r * np.c_[np.cos(arc_b), np.sin(arc_b)],
                          a + r * np.c_[np.cos(arc_a), np.sin(arc_a)]))
    return pts


def _draw_view(ax: Axes, axes_ij: tuple[int, int], cloud: Array | None, segs: Segments,
               chain: set[str], rs: fs.RunStyle, pair: tuple[Array, Array, float] | None,
               legend: bool) -> None:
    from matplotlib.patches import Polygon

    i, j = axes_ij
    if cloud is not None and len(cloud):
        ax.scatter(cloud[:, i], cloud[:, j], s=2.0, c=CLOUD_COLOUR, marker=".", lw=0,
                   label="obstacle cloud (the frame held)" if legend else None,
                   zorder=2)
    shown = {"chain": False, "rest": False}
    # the rest of the robot first, the controlled chain over it
    for k in sorted(range(len(segs.names)), key=lambda k: segs.names[k] in chain):
        name = segs.names[k]
        ours = name in chain
        key = "chain" if ours else "rest"
        label = None
        if legend and not shown[key]:
            label = f"controlled chain, {rs.label}" if ours else "rest of the robot"
            shown[key] = True
        poly = capsule_outline(segs.ends[k, 0, [i, j]], segs.ends[k, 1, [i, j]],
                               float(segs.radii[k]))
        ax.add_patch(Polygon(poly, closed=True, fc=rs.color if ours else ROBOT_GREY,
                             ec="0.2", lw=0.4, alpha=0.45, label=label, zorder=3))
    if pair is not None:
        p, s, _ = pair
        ax.plot([p[i], s[i]], [p[j], s[j]], color=PAIR_COLOUR, lw=1.2, marker="o", ms=2.5,
                label="nearest cloud point to a shape" if legend else None, zorder=4)
    # the view spans the controlled chain and the cloud (the rest may be cut)
    rows = [k for k, name in enumerate(segs.names) if name in chain] or list(
        range(len(segs.names)))
    pts = [segs.ends[rows].reshape(-1, 3)]
    if cloud is not None and len(cloud):
        pts.append(cloud)
    allp = np.concatenate(pts)
    r = float(segs.radii[rows].max())
    lo, hi = allp.min(axis=0) - r, allp.max(axis=0) + r
    ax.set_xlim(lo[i], hi[i])
    ax.set_ylim(lo[j], hi[j])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"{'xyz'[i]} (m)")
    ax.set_ylabel(f"{'xyz'[j]} (m)")


def snapshot_figure(runs: Sequence[ReplayRun]) -> Figure:
    """For each run, a top and a side view of the robot's shapes and the held
    obstacle cloud at the run's closest approach (one row per run)."""
    from hri_tools.robot import load_robot

    styles = fs.run_styles([r.label for r in runs])
    with fs.style():
        fig, axes = fs.figure(len(runs), len(VIEWS), height=3.1 * len(runs) + 0.3,
                              sharex=False, margins=MARGINS)
        fs.suptitle(fig, "The robot among the obstacle cloud at the closest approach "
                         "(base frame)")
        for row, (r, rs) in enumerate(zip(runs, styles, strict=True)):
            inst = closest_instant(r)
            if inst is None:
                for ax, (i, j) in zip(axes[row], (ij for _, ij in VIEWS), strict=True):
                    fs.no_data(ax, no_obstacle_message(r) if len(r.records["t"])
                               else "no control cycle in this time range")
                    ax.set_xlabel(f"{'xyz'[i]} (m)")
                    ax.set_ylabel(f"{'xyz'[j]} (m)")
                axes[row, 0].set_title(f"{r.label}\n{VIEWS[0][0]}", loc="left")
                axes[row, 1].set_title(f"\n{VIEWS[1][0]}", loc="left")
                continue
            model = load_robot(r.robot)
            segs = model.segments(r.q[inst.cycle])
            kept = 0 <= inst.frame < len(r.obstacle_clouds)
            cloud = r.obstacle_clouds[inst.frame] if kept else None
            pair = nearest_pair(cloud, segs) if cloud is not None else None
            for c, (ax, ij) in enumerate(zip(axes[row], (ij for _, ij in VIEWS), strict=True)):
                _draw_view(ax, ij, cloud, segs, set(r.segment_names), rs, pair,
                           legend=c == 0)
            t_log = float(replay_time(r, np.array([inst.t]))[0])
            if cloud is None:
                note = "the cloud was not kept (replay_log(keep_clouds=True))"
            elif pair is None:
                note = "the cloud held is empty"
            else:
                note = f"nearest of {len(cloud)} cloud points {pair[2] * 1e3:.0f} mm"
            axes[row, 0].set_title(f"{r.label}, t = {t_log:.2f} s: minimum {inst.source} "
                                   f"distance {inst.distance * 1e3:.0f} mm; {note}\n"
                                   f"{VIEWS[0][0]}", loc="left")
            axes[row, 1].set_title(f"\n{VIEWS[1][0]}", loc="left")
        # one entry per label, from the artists drawn (each run's chain in its colour)
        entries: dict[str, object] = {}
        for ax in axes[:, 0]:
            for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
                entries.setdefault(lab, h)
        if entries:
            rows = fs.legend_rows(len(entries), LEGEND_COLUMNS)
            fs.place(fig, MARGINS._replace(bottom=MARGINS.bottom + 0.16 * rows + 0.1))
            fig.legend(list(entries.values()), list(entries), loc="lower center",
                       ncol=LEGEND_COLUMNS)
    return fig
