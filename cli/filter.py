"""``hri filter``: robot removal over a log (§4.3), one method or all three compared."""

from __future__ import annotations

import contextlib
import itertools
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click
import numpy as np
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn
from rich.table import Table

from cli.common import NON_NEGATIVE, console, emit_json, err_console, writes_outputs
from cli.topic_options import topic_options
from hri_tools import config as cfg
from hri_tools.errors import InputError

if TYPE_CHECKING:
    from hri_tools.filtering import RobotFilter
    from hri_tools.filtering.logrun import LogFrame
    from hri_tools.frames import FrameSource
    from hri_tools.logs import LogReader

#: hri_tools.filtering.shapes.METHODS, spelled out so that ``hri filter --help`` and
#: completion import no library code; tests/cli/test_cli_main.py checks it.
METHODS_SHOWN = ("spheres", "cylinders", "ellipsoids")


@contextlib.contextmanager
def _progress(label: str, total: int, enabled: bool) -> Iterator[Callable[[Any], None] | None]:
    if not enabled or not err_console.is_terminal:
        yield None
        return
    with Progress(TextColumn(label), BarColumn(), MofNCompleteColumn(), console=err_console,
                  transient=True) as bar:
        task = bar.add_task(label, total=max(total, 1))
        yield lambda _frame: bar.advance(task)


def _source(reader: LogReader, model: Any, c: cfg.Config, extrinsics_path: str | None,
            opts: dict[str, Any]) -> FrameSource:
    """The log's frames: topics from the configuration, the options over them; the
    extrinsics file, else the log's TF tree or ground truth."""
    from hri_tools.frames import FrameSource, file_extrinsics, topics_from_config

    topics = topics_from_config(c.topics).overridden(**opts["topics"])
    ext = None
    if extrinsics_path is not None:
        from hri_tools.calibration import load_extrinsics

        ext = file_extrinsics(load_extrinsics(extrinsics_path).T_bd, str(extrinsics_path))
    return FrameSource(reader, model, topics, extrinsics=ext,
                       tolerance_ns=opts["tolerance_ns"])


def _filters(model: Any, c: cfg.Config, methods: tuple[str, ...], opts: dict[str, Any]
             ) -> dict[str, RobotFilter]:
    from hri_tools.filtering import RobotFilter

    f = c.filter
    margin = None if opts["no_reach"] else (
        opts["reach_margin"] if opts["reach_margin"] is not None else f.reach_margin)
    return {m: RobotFilter(model, m, opts["lam"] or f.lam,
                           f.padding if opts["padding"] is None else opts["padding"],
                           f.padding_per_link, margin,
                           f.workspace and not opts["no_workspace"],
                           c.sensor.min_range, c.sensor.max_range, c.robot.segments,
                           cylinder_caps=(f.cylinder_caps if opts["cylinder_caps"] is None
                                          else opts["cylinder_caps"]),
                           threads=opts["threads"] or f.threads, min_height=f.min_height)
            for m in methods}


def _frames(src: FrameSource, opts: dict[str, Any], with_labels: bool) -> Iterator[LogFrame]:
    start = src.reader.start_ns
    lo = None if opts["start"] is None else start + int(opts["start"] * 1e9)
    hi = None if opts["end"] is None else start + int(opts["end"] * 1e9)
    it = src.frames(start_ns=lo, end_ns=hi, with_labels=with_labels)
    return itertools.islice(it, opts["max_frames"]) if opts["max_frames"] else it


def _total(src: FrameSource, opts: dict[str, Any]) -> int:
    n = src.count
    return min(n, opts["max_frames"]) if opts["max_frames"] else n


def _lens(log: str, src: FrameSource) -> dict[str, Any]:
    """The depth camera's lens summary (library); a one-line warning on stderr when
    some pixels have no undistorted ray (their depth is read as no reading)."""
    from hri_tools.geometry.distortion import lens_note, lens_summary

    note = lens_note(src.camera, src.topics.depth)
    if note:
        err_console.print(f"hri: warning: {log}: {note}", markup=False, highlight=False,
                          soft_wrap=True)
    return lens_summary(src.camera)


def _ms(ts: list[float], p: float) -> float:
    return float(np.percentile(np.asarray(ts) * 1e3, p)) if ts else float("nan")


def _run_one(log: str, src: FrameSource, f: RobotFilter, opts: dict[str, Any],
             output: str | None, as_json: bool, plot: str | None) -> None:
    from hri_tools.filtering import export
    from hri_tools.filtering import labels as lab
    from hri_tools.filtering.accuracy import Accuracy, score
    from hri_tools.filtering.logrun import filter_frames
    from hri_tools.filtering.obstacles import drop_isolated_labels

    camera, ext = src.camera, src.extrinsics
    lens = _lens(log, src)
    suffix = Path(output).suffix.lower() if output else ""
    if output and suffix not in (".mcap", *export.CLOUD_SUFFIXES):
        raise InputError(f"{output}: output must be .mcap, .ply or .pcd")
    want = opts["frame"]
    skipped: Counter = Counter()
    classes = dict.fromkeys(lab.CLASS_NAMES, 0)
    times: list[float] = []
    isolated: list[list[int]] = []  # per filtered frame: [index, kept pixels dropped]
    acc, scored, n_frames = Accuracy(), 0, 0
    chosen: LogFrame | None = None
    writer = None
    if suffix == ".mcap":
        meta = {"source": "hri filter", "input": Path(log).name, "method": f.method,
                "lam": str(f.lam), "padding": str(f.padding),
                "reach_margin": str(f.reach_margin), "extrinsics": ext.source,
                "labels": "0 no reading, 1..L robot link index + 1, 2000 kept, "
                          "2001 out of reach, 2002 out of range"}
        # Signals: the CLI's handler (cli.common), which never raises inside a finaliser;
        # the log writer's own (handle_signals) can, and then loses the interrupt.
        from hri_tools.logs import LogWriter

        writer = export.FilterLogWriter(LogWriter(output, meta), camera,  # type: ignore[arg-type]
                                        model=f.model)
    with contextlib.ExitStack() as stack:
        if writer is not None:
            stack.enter_context(writer)
        bar = stack.enter_context(_progress(f"filtering ({f.method})", _total(src, opts),
                                            not as_json))
        frames = _frames(src, opts, with_labels=True)
        for fr in filter_frames(frames, f, camera, reuse=writer is not None and not plot,
                                progress=bar):
            n_frames += 1
            if fr.skipped:
                skipped[fr.skipped] += 1
                continue
            assert fr.result is not None
            times.append(fr.seconds)
            n_iso = drop_isolated_labels(fr.result.labels, fr.result.cloud.points,
                                         *opts["neighbours"])
            isolated.append([fr.index, n_iso])
            for k, v in fr.result.counts().items():
                classes[k] += v
            if fr.gt is not None:
                acc = acc + score(fr.result.labels, fr.gt)
                scored += 1
            if writer is not None:
                writer.write(fr)
            if chosen is None and (want is None or fr.index == want):
                chosen = fr
        if writer is not None:
            writer.add_metadata("hri_filter", {"frames": str(n_frames),
                                               "filtered": str(len(times)),
                                               "skipped": str(sum(skipped.values()))})
    if (suffix in export.CLOUD_SUFFIXES or plot) and chosen is None:
        which = f"frame {want}" if want is not None else "any frame"
        raise InputError(f"{log}: {which} could not be filtered "
                         f"({', '.join(skipped) or 'no such frame'})")
    if suffix in export.CLOUD_SUFFIXES:
        export.save_cloud(output, chosen)  # type: ignore[arg-type]
    if plot:
        from hri_tools.filtering.plots import shapes_figure

        assert chosen is not None and chosen.result is not None
        shapes_figure(chosen.depth, camera, chosen.T_bd, {f.method: (
            chosen.result.shapes, chosen.result.labels)}, plot, f"{Path(log).name}, frame "
            f"{chosen.index}")
    px = camera.width * camera.height
    out = {"log": log, "method": f.method, "extrinsics": {"source": ext.source,
                                                         "detail": ext.detail},
           "frames": n_frames, "filtered": len(times), "skipped": sum(skipped.values()),
           "skipped_reasons": dict(skipped), "pixels": classes,
           "isolated": {"total": sum(n for _, n in isolated), "per_frame": isolated},
           "ms_per_frame": {"median": _ms(times, 50), "p95": _ms(times, 95)},
           "mpts_per_s": px / _ms(times, 50) / 1e3 if times else float("nan"),
           "accuracy": acc.as_dict() if scored else None, "scored_frames": scored,
           "camera": lens, "output": output, "notes": list(src.notes)}
    if as_json:
        emit_json(out)
        return
    for note in src.notes:
        err_console.print(f"hri: warning: {log}: {note}", markup=False, highlight=False,
                          soft_wrap=True)
    console.print(f"[bold]{log}[/bold]: {f.method}, λ = {f.lam}, padding {f.padding} m, "
                  f"extrinsics from {ext.detail}")
    console.print(f"{n_frames} frames: {len(times)} filtered, {sum(skipped.values())} skipped")
    for reason, n in skipped.items():
        console.print(f"  skipped {n}: {reason}")
    t = Table(title="Pixels")
    for name in lab.CLASS_NAMES:
        t.add_column(name, justify="right")
    t.add_row(*(str(classes[k]) for k in lab.CLASS_NAMES))
    console.print(t)
    console.print(f"isolated kept pixels dropped (not obstacles, counted as out_of_reach): "
                  f"{out['isolated']['total']} in {sum(1 for _, n in isolated if n)} frame(s)")
    if times:
        console.print(f"depth → cloud → removal → crop: {_ms(times, 50):.2f} ms median, "
                      f"{_ms(times, 95):.2f} ms p95 per frame ({out['mpts_per_s']:.0f} Mpts/s)")
    if scored:
        console.print(f"against ground truth ({scored} frames): robot recall "
                      f"{100 * acc.recall:.3f} % ({acc.robot_left} points left), "
                      f"precision {100 * acc.precision:.3f} %, non-robot removed "
                      f"{100 * acc.false_removal_rate:.3f} %")
    if output:
        console.print(f"wrote {output}")


def _shapes_plot(log: str, src: FrameSource, filters: dict[str, RobotFilter],
                 opts: dict[str, Any], path: str) -> None:
    from hri_tools.filtering.plots import shapes_figure

    camera = src.camera
    want = opts["frame"]
    for fr in _frames(src, opts, False):
        if fr.skipped or (want is not None and fr.index != want):
            continue
        assert fr.q is not None and fr.T_bd is not None
        results = {}
        for m, f in filters.items():
            res = f(fr.depth, camera, fr.T_bd, fr.q)
            results[m] = (res.shapes, res.labels)
        shapes_figure(fr.depth, camera, fr.T_bd, results, path,
                      f"{Path(log).name}, frame {fr.index}: shapes (red), removed (blue), "
                      f"kept (orange)")
        return
    which = f"frame {want}" if want is not None else "any frame"
    raise InputError(f"{log}: {which} could not be filtered")


def _run_compare(log: str, src: FrameSource, filters: dict[str, RobotFilter],
                 opts: dict[str, Any], as_json: bool, plot: str | None,
                 shapes_plot: str | None) -> None:
    from hri_tools.filtering.compare import compare

    camera, ext = src.camera, src.extrinsics
    lens = _lens(log, src)
    with _progress("comparing", _total(src, opts), not as_json) as bar:
        cmp = compare(_frames(src, opts, True), filters, camera, opts["brute_frames"],
                      progress=bar)
    rows = cmp.table()
    if plot:
        from hri_tools.filtering.plots import comparison_figure

        comparison_figure(rows, plot, f"{Path(log).name}: {cmp.filtered} frames, "
                                      f"{camera.width}×{camera.height}")
    if shapes_plot:
        _shapes_plot(log, src, filters, opts, shapes_plot)
    out = {"log": log, "extrinsics": {"source": ext.source, "detail": ext.detail},
           "frames": cmp.frames, "filtered": cmp.filtered, "skipped": sum(cmp.skipped.values()),
           "skipped_reasons": dict(cmp.skipped), "size": [camera.width, camera.height],
           "camera": lens, "near_m": cmp.near, "methods": rows}
    if as_json:
        emit_json(out)
        return
    console.print(f"[bold]{log}[/bold]: {cmp.filtered} of {cmp.frames} frames "
                  f"({camera.width}×{camera.height}), extrinsics from {ext.detail}")
    for reason, n in cmp.skipped.items():
        console.print(f"  skipped {n}: {reason}")
    n_brute = len(cmp.runs[0].brute_s)
    t = Table(title="Speed (ms per frame, median/p95)",
              caption=f"removal: shapes at q + removal on the cloud; pipeline: depth → cloud → "
                      f"removal → crop; brute: removal, brute all: pipeline ({n_brute} frames); "
                      f"×: brute removal / removal")
    for col in ("method", "removal", "Mpts/s", "pipeline", "brute", "brute all", "×"):
        t.add_column(col, justify="left" if col == "method" else "right")
    for r in rows:
        same = "" if r["identical_to_brute"] else " ≠"
        t.add_row(str(r["method"]), f"{r['removal_ms']:.2f}/{r['removal_p95_ms']:.2f}",
                  f"{r['mpts_per_s']:.0f}",
                  f"{r['pipeline_ms']:.2f}/{r['pipeline_p95_ms']:.2f}",
                  f"{r['brute_removal_ms']:.1f}", f"{r['brute_ms']:.1f}{same}",
                  f"{r['speedup']:.0f}")
    console.print(t)
    t = Table(title="Accuracy against the ground-truth labels",
              caption=f"near: within {cmp.near} m of a link's surface")
    for col in ("method", "robot recall %", "robot left", "precision %", "non-robot removed %",
                "… near %", "obstacle removed %"):
        t.add_column(col, justify="left" if col == "method" else "right")
    for r in rows:
        n_ob = int(r.get("obstacle_points", 0))  # ground-truth obstacle pixels (label ≥ 1000)
        t.add_row(str(r["method"]), f"{100 * float(r['recall']):.3f}", str(r["robot_left"]),
                  f"{100 * float(r['precision']):.2f}",
                  f"{100 * float(r['false_removal_rate']):.3f}",
                  f"{100 * float(r['false_removal_rate_near']):.2f}",
                  f"{100 * int(r['obstacle_removed']) / n_ob:.2f}" if n_ob else "—")
    console.print(t)
    if not all(r["identical_to_brute"] for r in rows):
        err_console.print("hri: warning: the fast path differed from the brute force (≠)")
    if plot:
        console.print(f"wrote {plot}")


@click.command("filter")
@writes_outputs(inputs=("log", "config_path", "extrinsics_path"),
                files=("output", "plot", "shapes_plot"))
@click.argument("log", type=click.Path(dir_okay=False))
@click.option("--method", type=click.Choice(METHODS_SHOWN), default=None,
              help="Bounding shapes (default: filter.method of the configuration).")
@click.option("--compare", "do_compare", is_flag=True,
              help="Run all three methods on the same frames and compare them.")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="Configuration YAML (default: the built-in defaults).")
@click.option("--extrinsics", "extrinsics_path", type=click.Path(dir_okay=False), default=None,
              help="Extrinsics file from `hri calibrate` (default: the TF chain from the "
                   "robot to the depth image's frame, then /ground_truth/camera_pose).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="OUT.mcap (clouds and labels per frame) or OUT.ply / OUT.pcd (one frame).")
@click.option("--frame", type=int, default=None,
              help="Frame index for .ply/.pcd output and --plot (default: the first filtered).")
@click.option("--lam", type=click.IntRange(min=1), default=None, help="Shapes per link λ.")
@click.option("--padding", type=NON_NEGATIVE, default=None,
              help="Added to every link radius (m).")
@click.option("--reach-margin", type=NON_NEGATIVE, default=None,
              help="Keep points within this of the shapes (m).")
@click.option("--no-reach", is_flag=True, help="Skip the out-of-reach crop.")
@click.option("--no-workspace", is_flag=True, help="Skip the workspace ball of the crop.")
@click.option("--cylinder-caps/--no-cylinder-caps", default=None,
              help="Cylinders run one radius past each joint (default: filter.cylinder_caps, "
                   "true; --no-cylinder-caps is Algorithm II exactly).")
@click.option("--threads", type=click.IntRange(min=1), default=None,
              help="Threads of the compiled kernels (default: filter.threads, 1).")
@click.option("--start", type=NON_NEGATIVE, default=None, help="Start (s from the log start).")
@click.option("--end", type=NON_NEGATIVE, default=None, help="End (s from the log start).")
@click.option("--max-frames", type=click.IntRange(min=1), default=None)
@click.option("--tolerance-ms", type=NON_NEGATIVE, default=20.0, show_default=True,
              help="Largest gap to a joint state (and ground-truth pose) around a frame.")
@click.option("--brute-frames", type=click.IntRange(min=0), default=3, show_default=True,
              help="--compare: frames also run by the brute-force reference.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of tables.")
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="PNG: the comparison (--compare) or the shapes over a depth frame.")
@click.option("--shapes-plot", type=click.Path(dir_okay=False), default=None,
              help="--compare: PNG of every method's shapes over one depth frame (--frame).")
@topic_options
def filter_cmd(log: str, method: str | None, do_compare: bool, config_path: str | None,
               extrinsics_path: str | None, output: str | None, frame: int | None,
               lam: int | None, padding: float | None, reach_margin: float | None,
               no_reach: bool, no_workspace: bool, cylinder_caps: bool | None,
               threads: int | None,
               start: float | None, end: float | None, max_frames: int | None,
               tolerance_ms: float, brute_frames: int, as_json: bool, plot: str | None,
               shapes_plot: str | None, topics: dict[str, Any]) -> None:
    """Remove the robot from LOG's depth frames: spheres, cylinders or ellipsoids (§4.3),
    with the out-of-reach crop; write clouds and labels, or compare the methods."""
    from hri_tools.filtering import METHODS
    from hri_tools.logs import LogReader
    from hri_tools.robot import load_robot

    if do_compare and (method or output):
        raise InputError("--compare runs every method; it takes neither --method nor -o")
    if shapes_plot and not do_compare:
        raise InputError("--shapes-plot goes with --compare (one method: use --plot)")
    c = cfg.load(config_path)
    if lam is not None:
        cfg.check_lam(lam, len(c.robot.segments), "--lam")
    model = load_robot(c.robot)
    opts = {"lam": lam, "padding": padding, "reach_margin": reach_margin, "no_reach": no_reach,
            "no_workspace": no_workspace, "cylinder_caps": cylinder_caps, "threads": threads,
            "start": start, "end": end, "max_frames": max_frames,
            "tolerance_ns": int(tolerance_ms * 1e6), "brute_frames": brute_frames,
            "frame": frame, "topics": topics,
            "neighbours": (c.filter.neighbour_radius, c.filter.min_neighbours)}
    with LogReader(log) as reader:
        src = _source(reader, model, c, extrinsics_path, opts)
        if do_compare:
            _run_compare(log, src, _filters(model, c, METHODS, opts), opts, as_json,
                         plot, shapes_plot)
            return
        f = _filters(model, c, (method or c.filter.method,), opts)
        _run_one(log, src, next(iter(f.values())), opts, output, as_json, plot)
