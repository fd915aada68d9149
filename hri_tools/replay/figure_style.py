"""The one style of ``hri replay``'s and ``hri simulate``'s figures: fonts and
sizes for a paper, a colour and a line style per run, threshold lines, shaded
regulation intervals, the "no data" notice and the writer (PNG / SVG / PDF).

Figures are 7 in wide (a two-column page) with 8 pt text, on fixed margins in
inches (:class:`Margins`: room for the tick labels, axis labels, titles and a
figure legend, chosen per figure; no layout engine measures the text at save,
which cost as much as drawing); each run keeps its colour and line style in
every figure (the colour-blind safe Okabe-Ito palette, and a line style so that
a greyscale print still tells the runs apart). A curve with more samples than
the axes has pixel columns is drawn from each column's first, lowest, highest and
last sample (:func:`decimate`: the same pixels, extremes included)."""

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
    # titles at the axes' top (no tick labels there): not placed by measuring the axes
    "axes.titley": 1.0,
}

#: The top margin (in) above the suptitle.
SUPTITLE_PAD = 0.06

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


class Margins(NamedTuple):
    """A figure's fixed margins (in): above the first row (``top``: the suptitle and
    the first row's titles), below the last (``bottom``: x tick labels and label, a
    figure legend), left of the first column (``left``: y tick labels and label),
    right of the last (``right``), and between rows (``hspace``: a row's titles and
    the x tick labels above them) and columns (``wspace``)."""

    top: float = 0.5
    bottom: float = 0.42
    left: float = 0.64
    right: float = 0.16
    hspace: float = 0.32
    wspace: float = 0.75


def figure(rows: int = 1, cols: int = 1, *, height: float, sharex: bool = True,
           width: float = WIDTH, squeeze: bool = False, margins: Margins | None = None,
           **kw: Any) -> tuple[Figure, Any]:
    """A figure of ``rows`` × ``cols`` axes, ``width`` × ``height`` inches, on fixed
    ``margins`` (in; :func:`place`); None: matplotlib's constrained layout, which
    measures every text at save (for a figure whose labels are not known in advance).

    The figure is not registered with pyplot: nothing global holds it, it is freed
    with its last reference, and builders can run in several threads."""
    from matplotlib.figure import Figure

    if margins is None:
        fig = Figure(figsize=(width, height), layout="constrained")
        return fig, fig.subplots(rows, cols, sharex=sharex, squeeze=squeeze, **kw)
    fig = Figure(figsize=(width, height))
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=squeeze, **kw)
    place(fig, margins)
    return fig, axes


def place(fig: Figure, margins: Margins) -> None:
    """Put ``fig``'s grid of axes on ``margins`` (in)."""
    w, h = fig.get_size_inches()
    rows, cols = fig.axes[0].get_subplotspec().get_gridspec().get_geometry()
    m = margins
    ah = (h - m.top - m.bottom - (rows - 1) * m.hspace) / rows  # one axes' height (in)
    aw = (w - m.left - m.right - (cols - 1) * m.wspace) / cols
    fig.subplots_adjust(left=m.left / w, right=1 - m.right / w, bottom=m.bottom / h,
                        top=1 - m.top / h, hspace=m.hspace / ah, wspace=m.wspace / aw)


#: Room (in) beside the y tick labels: ticks (3.5 pt) and their pad (3.5 pt), the axis
#: label's pad (4 pt) and height (8 pt text), and a little air.
Y_LABEL_ROOM = (3.5 + 3.5 + 4.0 + 8.0 * 1.25) / 72 + 0.04


def fit_columns(fig: Figure) -> None:
    """Widen the left margin, and the gap before each further column, to the widest y
    tick labels of that column plus :data:`Y_LABEL_ROOM` where they need more than
    :func:`place` gave (tick labels' widths depend on the data: "0.8165" against
    "1.0"); measured with the Agg renderer's text metrics, without drawing."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not fig.axes or fig.get_layout_engine() is not None:  # a layout engine's own
        return
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    renderer = canvas.get_renderer()
    gs = fig.axes[0].get_subplotspec().get_gridspec()
    cols = gs.get_geometry()[1]
    need = [0.0] * cols  # per column: inches left of its axes
    for ax in fig.axes:
        spec = ax.get_subplotspec()
        if spec is None or spec.get_gridspec() is not gs:
            continue
        with style():
            labels = [t for t in ax.yaxis.get_ticklabels() if t.get_visible() and t.get_text()]
            if not labels:
                continue
            width = max(t.get_window_extent(renderer).width for t in labels) / fig.dpi
        c = spec.colspan.start
        need[c] = max(need[c], width + (Y_LABEL_ROOM if ax.get_ylabel() else 0.0))
    w, _ = fig.get_size_inches()
    sp = fig.subplotpars
    left = sp.left * w
    aw = (sp.right - sp.left) * w / (cols + (cols - 1) * sp.wspace)  # one axes' width (in)
    gap = sp.wspace * aw
    new_left, new_gap = max(left, need[0]), max([gap, *need[1:]])
    if new_left > left or new_gap > gap:
        aw = ((sp.right * w) - new_left - (cols - 1) * new_gap) / cols
        fig.subplots_adjust(left=new_left / w, wspace=new_gap / aw if cols > 1 else sp.wspace)


def suptitle(fig: Figure, text: str) -> None:
    """``fig``'s title, :data:`SUPTITLE_PAD` inches below its top edge."""
    fig.suptitle(text, y=1 - SUPTITLE_PAD / fig.get_size_inches()[1], va="top")


def legend_rows(entries: int, ncol: int) -> int:
    """Rows of a legend of ``entries`` in ``ncol`` columns."""
    return -(-entries // ncol)


def decimate(x: NDArray[np.float64], y: NDArray[np.float64], columns: int
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(x, y) of a curve sampled in increasing ``x``, as drawn on ``columns`` pixel
    columns: with more than 4 samples per column, each run of samples of one column
    becomes its first, lowest, highest and last sample (in their order; NaN samples,
    a gap, are left out of a column's extremes, and a column of NaNs stays a gap), so
    that the drawn line covers the same pixels, its minimum and maximum included;
    else the samples as they are."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = len(x)
    if columns < 1 or n <= 4 * columns or x[-1] <= x[0]:
        return x, y
    col = np.minimum(((x - x[0]) / (x[-1] - x[0]) * columns).astype(np.int64), columns - 1)
    start = np.flatnonzero(np.r_[True, col[1:] != col[:-1]])  # each column's first sample
    end = np.r_[start[1:], n] - 1
    lo = np.where(np.isnan(y), np.inf, y)
    hi = np.where(np.isnan(y), -np.inf, y)
    i_lo = _segment_arg(lo, start, np.minimum)
    i_hi = _segment_arg(hi, start, np.maximum)
    gap = ~np.isfinite(lo[i_lo])  # the column holds only NaNs
    i_lo[gap] = start[gap]
    i_hi[gap] = start[gap]
    keep = np.unique(np.concatenate([start, end, i_lo, i_hi]))
    return x[keep], y[keep]


def _segment_arg(v: NDArray[np.float64], start: NDArray[np.int64], op: Any
                 ) -> NDArray[np.int64]:
    """Per segment ``v[start[k]:start[k + 1]]`` (``start`` increasing, from 0), the
    index in ``v`` of its first extreme (``op``: np.minimum or np.maximum)."""
    best = op.reduceat(v, start)
    seg = np.repeat(np.arange(len(start)), np.diff(np.r_[start, len(v)]))
    hit = np.flatnonzero(v == best[seg])
    sh = seg[hit]  # increasing; every segment attains its extreme
    return hit[np.r_[True, sh[1:] != sh[:-1]]]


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
    fit_columns(fig)  # fixed margins: room for the tick labels drawn
    with style():
        return save_figure(fig, Path(out_dir) / f"{name}.{fmt}", fmt=fmt, dpi=PNG_DPI)


def plot(ax: Axes, x: NDArray[np.float64], y: NDArray[np.float64], **kw: Any) -> Any:
    """``ax.plot(x, y, **kw)`` of a curve in increasing ``x``, decimated to the axes'
    pixel columns at :data:`PNG_DPI` (:func:`decimate`; its position is fixed by
    :func:`place`)."""
    width_in = ax.get_position().width * ax.get_figure(root=True).get_size_inches()[0]
    return ax.plot(*decimate(x, y, int(width_in * PNG_DPI)), **kw)
