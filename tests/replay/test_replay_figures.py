"""The figures of ``hri replay`` and ``hri simulate``: files in each format, the
"no data" notice, a unit on every axis, legends made from the drawn artists,
threshold lines at the run's ρ and η_lim, joint names, the snapshot's nearest
pair, byte-identical vector files, and ``--figure-format`` on both commands."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from matplotlib.collections import Collection
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from hri_tools.config import Config
from hri_tools.geometry.segment import closest_point_on_segment
from hri_tools.plotting import FORMATS, FigureFormatError
from hri_tools.replay import figure_style as fs
from hri_tools.replay.figure_panels import FigureRun, distances_figure, errors_figure
from hri_tools.replay.figures import NAMES, chain_joint_names, plot_replay, replay_figures
from hri_tools.replay.run import ReplayOptions, replay_log
from hri_tools.replay.sim_figures import plot_run_figures, simulation_figures
from hri_tools.replay.simulate import run_scenario
from hri_tools.replay.snapshot_figure import closest_instant, nearest_pair
from hri_tools.robot import load_robot

#: An axis label ends with its unit in parentheses.
UNIT = re.compile(r"\((m|mm|s|rad|mrad|m/s|rad/s)\)$")
MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF-"}


def _cfg(rho: float = 0.6, eta_lim: float = 0.6) -> Config:
    c = Config()
    return dataclasses.replace(c, controller=dataclasses.replace(c.controller, rho=rho,
                                                                 eta_lim=eta_lim))


@pytest.fixture(scope="module")
def runs(circle_log):
    """2 s of exp3 (the operator approaching), with and without avoidance, with
    non-default ρ and η_lim so that the threshold lines must come from the run."""
    cfg = _cfg(rho=0.55, eta_lim=0.45)
    return [replay_log(circle_log, cfg, ReplayOptions(avoidance=av), keep_clouds=True)
            for av in (True, False)]


@pytest.fixture(scope="module")
def sim_runs():
    return [run_scenario("sim4", avoidance=av, duration=1.0) for av in (True, False)]


@pytest.fixture(scope="module")
def figs(runs):
    """The replay's figures for both runs (built once; the tests only read them)."""
    return replay_figures(runs)


@pytest.fixture(scope="module")
def single_figs(runs):
    return replay_figures(runs[:1])


@pytest.fixture(scope="module")
def sim_figs(sim_runs):
    return simulation_figures(sim_runs)


def _all_axes(figs):
    return [(name, ax) for name, fig in figs.items() for ax in fig.axes]


def _texts(fig) -> list[str]:
    out = [t.get_text() for t in fig.texts]
    for ax in fig.axes:
        out += [t.get_text() for t in ax.texts]
    return out


def _check_file(path, fmt):
    data = path.read_bytes()
    if fmt == "svg":
        assert b"<svg" in data[:2000] and data.rstrip().endswith(b"</svg>")
    else:
        assert data.startswith(MAGIC[fmt])


def test_replay_figures_for_both_runs_are_png_files(runs, tmp_path):
    paths = plot_replay(runs, tmp_path)
    assert [p.name for p in paths] == [f"{n}.png" for n in NAMES]
    for p in paths:
        _check_file(p, "png")


def test_a_single_run_as_svg(runs, tmp_path):
    # PDF: the command-line test below
    fmt = "svg"
    paths = plot_replay(runs[:1], tmp_path, fmt=fmt)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{n}.{fmt}" for n in NAMES)
    for p in paths:
        _check_file(p, fmt)


def test_vector_figures_are_byte_identical(runs, tmp_path):
    # PNG: tests/replay/test_replay_run.py (the whole output folder)
    for fmt in ("svg", "pdf"):
        a = fs.save(errors_figure([_fig_run(r) for r in runs]), tmp_path / "a", "e", fmt)
        b = fs.save(errors_figure([_fig_run(r) for r in runs]), tmp_path / "b", "e", fmt)
        assert a.read_bytes() == b.read_bytes(), fmt


def test_unknown_format_is_refused(runs, tmp_path):
    with pytest.raises(FigureFormatError, match="jpg"):
        plot_replay(runs, tmp_path, fmt="jpg")
    assert not list(tmp_path.iterdir())


def _fig_run(run):
    from hri_tools.replay.figures import figure_run

    return figure_run(run)


def test_every_axis_label_carries_a_unit(figs, single_figs, sim_figs):
    for group in (figs, single_figs, sim_figs):
        for name, fig in group.items():
            assert any(ax.get_xlabel() for ax in fig.axes), name
        for name, ax in _all_axes(group):
            assert UNIT.search(ax.get_ylabel()), (name, ax.get_ylabel())
            if ax.get_xlabel():
                assert UNIT.search(ax.get_xlabel()), (name, ax.get_xlabel())
            assert not re.search(r"\(\d\.\d+\)", ax.get_ylabel()), "an equation as a unit"


def _legends(fig):
    for ax in fig.axes:
        if ax.get_legend() is not None:
            yield ax.get_legend(), [*ax.get_lines(), *ax.patches, *ax.collections]
    for leg in fig.legends:
        yield leg, [a for ax in fig.axes
                    for a in (*ax.get_lines(), *ax.patches, *ax.collections)]


def test_legend_entries_show_the_drawn_line_styles_and_markers(figs, sim_figs):
    checked = 0
    for group in (figs, sim_figs):
        for fig in group.values():
            for leg, artists in _legends(fig):
                for handle, text in zip(leg.legend_handles, leg.get_texts(), strict=True):
                    drawn = [a for a in artists if a.get_label() == text.get_text()]
                    assert drawn, text.get_text()
                    a = drawn[0]
                    if isinstance(handle, Line2D):
                        assert handle.get_linestyle() == a.get_linestyle(), text.get_text()
                        assert handle.get_marker() == a.get_marker(), text.get_text()
                        assert handle.get_color() == a.get_color(), text.get_text()
                    elif isinstance(handle, Collection):
                        assert np.array_equal(handle.get_facecolor(), a.get_facecolor())
                    else:
                        assert isinstance(handle, Patch | Rectangle)
                        assert handle.get_facecolor() == a.get_facecolor(), text.get_text()
                    checked += 1
    assert checked > 40


def test_no_legend_or_title_describes_styles_in_words(figs):
    for fig in figs.values():
        words = " ".join(_texts(fig) + [fig.get_suptitle()]
                         + [ax.get_title(loc) for ax in fig.axes for loc in ("left", "center")])
        assert not re.search(r"\b(dashed|dotted|solid)\b", words)


def _hlines(ax, prefix):
    return [ln for ln in ax.get_lines() if ln.get_label().startswith(prefix)]


def test_threshold_lines_are_at_the_runs_rho_and_eta_lim(runs, figs):
    fig = figs["distances"]
    rho = [ln for ax in fig.axes for ln in _hlines(ax, "ρ =")]
    eta = [ln for ax in fig.axes for ln in _hlines(ax, "η_lim =")]
    contact = [ln for ax in fig.axes for ln in _hlines(ax, "contact")]
    assert len(rho) == 1 and np.allclose(rho[0].get_ydata(), 0.55)
    assert len(eta) == 1 and np.allclose(eta[0].get_ydata(), 0.45)
    assert len(contact) == 3 and all(np.allclose(c.get_ydata(), 0.0) for c in contact)
    assert runs[0].rho == 0.55 and runs[0].eta_lim == 0.45


def test_the_difference_panel_is_with_minus_without(runs, figs, single_figs):
    fig = figs["distances"]
    ax = fig.axes[-1]
    (line,) = [ln for ln in ax.get_lines() if "−" in ln.get_label()]
    a, b = runs
    _, ia, ib = np.intersect1d(np.round(a.truth_t * 1e9), np.round(b.truth_t * 1e9),
                               return_indices=True)
    want = (a.truth_min_robot[ia] - b.truth_min_robot[ib]) * 1e3
    assert np.allclose(line.get_ydata(), want, equal_nan=True)
    assert ax.get_ylabel() == "difference (mm)"
    single = single_figs["distances"]
    assert len(single.axes) == len(fig.axes) - 1  # no difference for one run


def test_regulation_intervals_are_shaded(runs, figs):
    fig = figs["errors"]
    t = runs[0].records["t"]
    spans = fs.intervals(t, runs[0].records["regulating"])
    assert spans  # the operator comes within ρ in the first 2 s of exp3
    labels = [p.get_label() for p in fig.axes[0].patches]
    assert any(lab.startswith("regulating") for lab in labels)


def test_intervals_against_a_loop():
    t = np.arange(10.0)
    flag = np.array([0, 1, 1, 0, 0, 1, 0, 1, 1, 1], bool)
    want, start = [], None
    for k, f in enumerate(flag):
        if f and start is None:
            start = k
        if not f and start is not None:
            want.append((t[start], t[k]))
            start = None
    want.append((t[start], t[-1]))
    assert fs.intervals(t, flag) == want


def test_joint_names_label_the_joint_velocities(runs, figs, sim_figs):
    names = load_robot().chain(runs[0].chain).joint_names
    assert chain_joint_names(runs[0]) == names
    for group in (figs, sim_figs):
        fig = group["joint_control"]
        legend = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
        assert set(names) <= set(legend)
        assert not any(re.fullmatch(r"u_?\d+", lab) for lab in legend)


def _empty_run(**kw) -> FigureRun:
    base = {"label": "with avoidance", "t": np.zeros(0), "records": {
        k: np.zeros((0, 3)) for k in ("p", "p_d", "e_p", "e_o", "v_p", "v_o", "f_r")}
        | {"u": np.zeros((0, 8)), "d_ee": np.zeros(0), "eta": np.zeros((0, 8)),
           "regulating": np.zeros(0, bool)},
        "truth_t": np.zeros(0), "truth_min": np.zeros(0), "truth_what": "robot",
        "segment_radii": np.full(8, 0.1), "rho": 0.6, "eta_lim": 0.6, "v_max": 0.35,
        "joint_names": ()}
    return FigureRun(**(base | kw))


def test_a_figure_with_no_data_says_so(closed_loop_log):
    # the first second of exp1: the operator is beyond reach, the cloud empty
    run = replay_log(closed_loop_log, options=ReplayOptions(end=1.0, ground_truth=False))
    assert not np.isfinite(run.records["d_ee"]).any()
    figs = replay_figures([run])
    assert "no obstacle in this time range" in _texts(figs["distances"])
    assert "no obstacle in this time range" in _texts(figs["snapshot"])
    for ax in figs["distances"].axes:
        assert ax.get_xlim()[0] >= 0.0 or not ax.get_xticks().size
    empty = distances_figure([_empty_run()])
    assert "no control cycle in this time range" in _texts(empty)
    none = dataclasses.replace(_empty_run(), t=np.arange(3) * 0.002, records=dict(
        _empty_run().records, d_ee=np.full(3, np.inf), eta=np.full((3, 8), np.inf),
        regulating=np.zeros(3, bool)), no_obstacle="no obstacle in this log")
    assert "no obstacle in this log" in _texts(distances_figure([none]))
    position = dataclasses.replace(none, records=dict(
        none.records, e_p=np.full((3, 3), 0.01), e_o=np.zeros((3, 3))))
    fig = errors_figure([position])
    assert "position task: no orientation error" in _texts(fig)
    assert len(fig.axes[-1].get_xticks()) > 0  # the time axis is kept for the panel above


def test_the_snapshot_is_at_the_minimum_and_joins_the_nearest_pair(runs, figs):
    run = runs[1]
    inst = closest_instant(run)
    assert inst is not None and inst.source == "true"
    assert inst.distance == pytest.approx(np.min(run.truth_min_robot))
    assert run.frames.t[inst.frame] <= inst.t < (run.frames.t[inst.frame + 1]
                                                 if inst.frame + 1 < len(run.frames.t)
                                                 else np.inf)
    cloud = run.obstacle_clouds[inst.frame]
    segs = load_robot().segments(run.q[inst.cycle])
    p, s, d = nearest_pair(cloud, segs)
    # reference: the geometry module's closest points, segment by segment
    ref = min(float(np.min(closest_point_on_segment(a, b, cloud)[1]) - r)
              for (a, b), r in zip(segs.ends, segs.radii, strict=True))
    assert d == pytest.approx(ref, abs=1e-12)
    assert np.linalg.norm(p - s) == pytest.approx(abs(d), abs=1e-12)
    fig = figs["snapshot"]
    assert len(fig.axes) == 4
    titles = " ".join(ax.get_title("left") for ax in fig.axes)
    assert f"{inst.distance * 1e3:.0f} mm" in titles


def test_simulate_figures(sim_runs, sim_figs, tmp_path):
    # SVG: the command-line test below
    paths = plot_run_figures(sim_runs, tmp_path, fmt="png")
    assert {p.stem for p in paths} == {"ee_position", "errors", "cartesian_control",
                                       "joint_control", "min_distance", "trajectory"}
    for p in paths:
        _check_file(p, "png")
    fig = sim_figs["min_distance"]
    rho = [ln for ax in fig.axes for ln in _hlines(ax, "ρ =")]
    assert len(rho) == 1 and np.allclose(rho[0].get_ydata(), sim_runs[0].rho)


def test_the_cli_constant_is_the_library_s():
    from cli.replay import FIGURE_FORMATS

    assert FIGURE_FORMATS == FORMATS


def test_figure_format_option_on_replay_and_simulate(closed_loop_log, tmp_path, hri_cli):
    code, _, err = hri_cli("replay", str(closed_loop_log), "--end", "0.3", "--no-mcap",
                           "--figure-format", "pdf", "-o", str(tmp_path / "r"))
    assert code == 0, err
    files = {p.name for p in (tmp_path / "r").iterdir()}
    assert files >= {f"{n}.pdf" for n in NAMES} and not any(f.endswith(".png") for f in files)
    _check_file(tmp_path / "r" / "distances.pdf", "pdf")
    code, _, err = hri_cli("simulate", "--scenario", "sim1", "--duration", "0.2",
                           "--figure-format", "svg", "-o", str(tmp_path / "s"))
    assert code == 0, err
    assert {p.suffix for p in (tmp_path / "s").iterdir()} == {".json", ".svg"}
    _check_file(tmp_path / "s" / "min_distance.svg", "svg")
    code, _, err = hri_cli("simulate", "--scenario", "sim1", "--duration", "0.2",
                           "--figure-format", "gif", "-o", str(tmp_path / "g"))
    assert code == 2 and "--figure-format" in err


def test_the_snapshot_without_kept_clouds_says_so(runs):
    from hri_tools.replay.snapshot_figure import snapshot_figure

    fig = snapshot_figure([dataclasses.replace(runs[0], obstacle_clouds=[])])
    title = fig.axes[0].get_title("left")
    assert "the cloud was not kept" in title
    assert fig.axes[0].patches  # the robot's shapes are still drawn


def test_a_capsule_outline_lies_at_its_radius_from_the_axis():
    from hri_tools.replay.snapshot_figure import capsule_outline

    a, b, r = np.array([0.1, -0.2]), np.array([0.5, 0.3]), 0.07
    poly = capsule_outline(a, b, r)
    _, d = closest_point_on_segment(np.r_[a, 0.0], np.r_[b, 0.0], np.c_[poly, np.zeros(len(poly))])
    assert np.allclose(d, r, atol=1e-12)
    circle = capsule_outline(a, a, r)
    assert np.allclose(np.linalg.norm(circle - a, axis=1), r)


def test_decimate_keeps_every_pixel_column_s_extremes():
    """Against a brute-force pass over the columns: each column keeps its minimum and
    maximum (NaN left out, a column of NaNs a gap), its first and last sample; a curve
    with few samples per column is left as it is."""
    rng = np.random.default_rng(3)
    x = np.arange(30_000) / 500.0
    y = np.sin(40 * x) + rng.normal(0, 0.1, x.size)
    y[1000:1500] = np.nan
    y[5000] = np.nan
    columns = 700
    xd, yd = fs.decimate(x, y, columns)
    assert len(xd) < 4 * columns and np.all(np.diff(xd) > 0)
    assert np.isin(xd, x).all() and np.array_equal(yd, y[np.searchsorted(x, xd)],
                                                   equal_nan=True)
    col = np.minimum(((x - x[0]) / (x[-1] - x[0]) * columns).astype(int), columns - 1)
    col_d = col[np.searchsorted(x, xd)]
    for c in range(columns):
        got, want = yd[col_d == c], y[col == c]
        assert x[col == c][0] in xd[col_d == c] and x[col == c][-1] in xd[col_d == c]
        if np.isnan(want).all():
            assert np.isnan(got).all()
        else:
            assert np.nanmin(got) == np.nanmin(want) and np.nanmax(got) == np.nanmax(want)
    short = x[:2000], y[:2000]
    assert all(np.array_equal(a, b, equal_nan=True)
               for a, b in zip(fs.decimate(*short, columns), short, strict=True))


def test_every_text_lies_inside_its_figure(figs, sim_figs):
    """On the fixed margins nothing is clipped: drawn at the PNG resolution, every
    axes with its tick labels, axis labels, title and legend, the figure's title and
    its legend lie inside the figure. Each figure kind is drawn once, in its layout
    with the most text: the replay's for two runs (a single run's figures have the
    same panels less the difference panel, and fewer legend entries) and the
    simulation's."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from hri_tools.plotting import PNG_DPI

    for group in (figs, sim_figs):
        for name, fig in group.items():
            fs.fit_columns(fig)  # as fs.save does
            fig.set_dpi(PNG_DPI)
            renderer = FigureCanvasAgg(fig).get_renderer()
            with fs.style():
                fig.draw(renderer)
            box = fig.bbox
            parts = [(f"axes {ax.get_ylabel()!r} {ax.get_title('left')!r}", ax)
                     for ax in fig.axes] + [("legend", leg) for leg in fig.legends]
            parts += [(t.get_text(), t) for t in fig.texts if t.get_text()]
            for what, artist in parts:
                e = artist.get_tightbbox(renderer)
                assert e.x0 >= box.x0 - 1 and e.x1 <= box.x1 + 1 and e.y0 >= box.y0 - 1 \
                    and e.y1 <= box.y1 + 1, (name, what, e, box)
