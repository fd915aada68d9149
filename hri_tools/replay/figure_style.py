"""The one style of ``hri replay``'s and ``hri simulate``'s figures: fonts and
sizes for a paper, a colour and a line style per run, threshold lines, shaded
regulation intervals, the "no data" notice and the writer (PNG / SVG / PDF).

Figures are 7 in wide (a two-column page) with 8 pt text, drawn with
matplotlib's constrained layout; each run keeps its colour and line style in
every figure (the colour-blind safe Okabe-Ito palette, and a line style so that
a greyscale print still tells the runs apart)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from hri_tools.plotting import PNG_DPI, check_format, save_figure
from hri_tools.replay.metrics_common import rotation_angle as _rotation_angle

if TYPE_CHECKING:  # matplotlib loads only when a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Figure width (in): a two-column page's text width.
WIDTH = 7.0

#: rcParams of every replay / simulate figure.
RC: dict[str, Any] = {
    "font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 7,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "figure.titlesize": 9,
    "lines.linewidth": 1.1, "axes.linewidth": 0.6, "grid.linewidth": 0.4,
    "grid.alpha": 0.35, "axes.grid": True, "legend.frameon": True,
    "legend.framealpha": 0.85, "legend.edgecolor": "none",
    "axes.spines.top": False, "axes.spines.right": False,
    "savefig.dpi": PNG_DPI, "figure.dpi": 100,
}

#: Okabe-Ito colours, one per run in order.
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9")
#: A line style per run, in the same order.
LINESTYLES = ("-", "--", "-.", ":")
#: Colours of the reference lines: thresholds and contact.
THRESHOLD_COLOUR = "0.35"
CONTACT_COLOUR = "#000000"
#: Shade of the regulation intervals that every run shares.
SHADE_COLOUR = "0.45"


class RunStyle(NamedTuple):
    """How one run is drawn: matplotlib colour and line style, and its label."""

    color: str
    ls: str
    label: str


#: Runs drawn alike in every figure of both commands: with avoidance blue and
#: solid, without vermillion and dashed.
KNOWN = {"with avoidance": 0, "without avoidance": 1}


def run_styles(labels: Sequence[str]) -> list[RunStyle]:
    """The style of each run: by :data:`KNOWN` when every label is known, else by
    position (the first run blue and solid)."""
    index = ([KNOWN[lab] for lab in labels] if all(lab in KNOWN for lab in labels)
             else list(range(len(labels))))
    return [RunStyle(PALETTE[i % len(PALETTE)], LINESTYLES[i % len(LINESTYLES)], lab)
            for i, lab in zip(index, labels, strict=True)]


@contextlib.contextmanager
def style() -> Iterator[None]:
    """Matplotlib with :data:`RC`, for building a figure."""
    import matplotlib

    with matplotlib.rc_context(RC):
        yield


def figure(rows: int = 1, cols: int = 1, *, height: float, sharex: bool = True,
           width: float = WIDTH, squeeze: bool = False, **kw: Any) -> tuple[Figure, Any]:
    """A figure of ``rows`` × ``cols`` axes, ``width`` × ``height`` inches, with
    constrained layout (no second draw to measure it, as tight layout does).

    The figure is not registered with pyplot: nothing global holds it, it is freed
    with its last reference, and builders can run in several threads."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    return fig, fig.subplots(rows, cols, sharex=sharex, squeeze=squeeze, **kw)


def intervals(t: NDArray[np.float64], flag: NDArray[np.bool_]) -> list[tuple[float, float]]:
    """The [start, end) time intervals (s) where ``flag`` holds, from per-cycle
    samples at times ``t`` (s); an interval still open at the end closes at t[-1]."""
    flag = np.asarray(flag, dtype=bool)
    if flag.size == 0:
        return []
    edges = np.diff(np.concatenate(([0], flag.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    return [(float(t[a]), float(t[min(b, len(t) - 1)])) for a, b in zip(starts, ends,
                                                                         strict=True)]


def shade(ax: Axes, spans: Sequence[tuple[float, float]], rs: RunStyle, *,
          label: bool = True) -> None:
    """Shade ``spans`` (s) in the run's colour; one legend entry
    "regulating (run)" when ``label``."""
    for k, (a, b) in enumerate(spans):
        ax.axvspan(a, b, color=rs.color, alpha=0.12, lw=0,
                   label=f"regulating ({rs.label})" if label and k == 0 else None)


def threshold(ax: Axes, y: float, label: str, *, ls: Any = (0, (6, 3)),
              color: str = THRESHOLD_COLOUR) -> None:
    """A horizontal reference line at ``y`` (the axis' unit) with a legend entry."""
    if np.isfinite(y):
        ax.axhline(y, color=color, lw=0.8, ls=ls, label=label, zorder=1)


def contact(ax: Axes) -> None:
    """The contact line, distance 0."""
    ax.axhline(0.0, color=CONTACT_COLOUR, lw=0.7, ls="-", label="contact (0 m)", zorder=1)


def no_data(ax: Axes, message: str, *, keep_x: bool = False) -> None:
    """Say ``message`` in the middle of ``ax`` instead of drawing empty axes over
    matplotlib's default range; ``keep_x``: keep the x ticks (an axis shared with
    panels that have data)."""
    ax.text(0.5, 0.5, message, transform=ax.transAxes, ha="center", va="center",
            fontsize=9, color="0.3")
    if not keep_x:
        ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)


def finite(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """``values`` with ±inf (no obstacle point) as NaN, which matplotlib leaves out."""
    v = np.asarray(values, dtype=float)
    return np.where(np.isfinite(v), v, np.nan)


def has_data(*arrays: NDArray[np.float64]) -> bool:
    """Whether any of ``arrays`` holds a finite value."""
    return any(np.asarray(a).size and np.isfinite(np.asarray(a, dtype=float)).any()
               for a in arrays)


def legend(ax: Axes, **kw: Any) -> None:
    """The legend of ``ax``, made from its labelled artists (so that each entry
    shows the line style or marker actually drawn), if it has any."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, **kw)


def angle_scale(theta_rad: NDArray[np.float64]) -> tuple[float, str]:
    """(scale, unit) to plot angles ``theta_rad`` (rad): mrad when all are below
    0.1 rad, else rad."""
    v = np.asarray(theta_rad, dtype=float)
    v = v[np.isfinite(v)]
    return (1e3, "mrad") if v.size == 0 or np.abs(v).max() < 0.1 else (1.0, "rad")


def rotation_angle(e_o: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation angle θ (rad) of the orientation error from the quaternion error's
    vector parts e_o (T, 3): :func:`~hri_tools.replay.metrics_common.rotation_angle`
    of their norms, eq. (3.17)."""
    n = np.linalg.norm(np.asarray(e_o, dtype=float).reshape(len(e_o), -1), axis=1)
    return _rotation_angle(n)


def save(fig: Figure, out_dir: str | Path, name: str, fmt: str) -> Path:
    """Write ``fig`` as ``out_dir/name.fmt`` (atomic; PNG at :data:`PNG_DPI` dpi)
    and close it."""
    check_format(fmt)
    with style():
        return save_figure(fig, Path(out_dir) / f"{name}.{fmt}", fmt=fmt, dpi=PNG_DPI)
