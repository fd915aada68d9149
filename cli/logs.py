"""``hri info``, ``hri doctor`` and ``hri convert``: look at, check, repair and import logs."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

import click
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from cli.common import NON_NEGATIVE, console, emit_json, err_console, writes_outputs

_STATUS_STYLE = {"passed": "green", "warned": "yellow", "failed": "bold red"}


@contextlib.contextmanager
def _progress(label: str, enabled: bool) -> Iterator[Callable[[int, int], None] | None]:
    """A rich progress bar on stderr (a terminal only); yields the progress callback."""
    if not enabled or not err_console.is_terminal:
        yield None
        return
    with Progress(TextColumn(label), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                  TimeRemainingColumn(), console=err_console, transient=True) as bar:
        task = bar.add_task(label, total=1)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=max(total, 1))

        yield update


def _fmt_bytes(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024  # type: ignore[assignment]
    return str(n)


@click.command()
@writes_outputs(inputs=("log",), files=("plot_path",))
@click.argument("log", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of tables.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Also write a PNG timeline of the messages per topic.")
def info(log: str, as_json: bool, plot_path: str | None) -> None:
    """Duration, topics, types, counts, rates, sizes, encodings, cameras, joints of LOG."""
    from hri_tools.logs.info import log_info

    li = log_info(log)
    if plot_path:
        from hri_tools.logs.plot import plot_timeline

        plot_timeline(log, plot_path)
    if as_json:
        emit_json(li.to_dict())
        return
    meta = li.metadata.get("hri", {})
    console.print(f"[bold]{li.path}[/bold]  {_fmt_bytes(li.file_size)}, profile "
                  f"{li.profile!r}, written by {li.library!r}")
    console.print(f"duration [cyan]{li.duration_s:.3f} s[/cyan], {li.message_count} messages "
                  f"in {li.chunk_count} chunks ({', '.join(li.compression) or 'none'})"
                  + (f"; source {meta.get('source')}" if meta.get("source") else ""))
    console.print(f"read: {li.layout}")
    t = Table(title="Topics")
    for col in ("topic", "type", "ch", "count", "rate (Hz)", "size", "encoding / frame"):
        t.add_column(col, justify="right" if col in ("ch", "count", "rate (Hz)", "size")
                     else "left", overflow="fold", no_wrap=col == "topic")
    for ts in li.topics:
        detail = ts.frame_id or ""
        if ts.encoding:
            detail = f"{ts.encoding} {ts.width}x{ts.height} {ts.frame_id}"
        t.add_row(ts.topic, ts.type, str(ts.channels), str(ts.count),
                  f"{ts.rate_hz:.1f}" if ts.rate_hz else "-", _fmt_bytes(ts.bytes), detail)
    console.print(t)
    console.print("(ch: the channels a topic is written on, read as one stream)")
    if li.cameras:
        t = Table(title="Camera models (CameraInfo)")
        for col in ("topic", "frame", "size", "fx", "fy", "cx", "cy", "distortion"):
            t.add_column(col)
        for c in li.cameras:
            dist = "none" if not any(c.distortion) else \
                f"{c.distortion_model} {[round(x, 4) for x in c.distortion]}"
            if not c.readable:
                dist += f" (not supported: {c.refused})"
            t.add_row(c.topic, c.frame_id, f"{c.width}x{c.height}", f"{c.fx:.2f}",
                      f"{c.fy:.2f}", f"{c.cx:.2f}", f"{c.cy:.2f}", dist)
        console.print(t)
    if li.joint_names:
        console.print(f"joints ({len(li.joint_names)}): " + ", ".join(li.joint_names))
    if li.metadata:
        t = Table(title="Metadata")
        for col in ("record", "key", "value"):
            t.add_column(col)
        for name, data in li.metadata.items():
            for k, v in data.items():
                t.add_row(name, k, v if len(v) < 80 else v[:77] + "...")
        console.print(t)


@click.command()
@writes_outputs(inputs=("log", "config_path"), files=("recover_to",))
@click.argument("log", type=click.Path(dir_okay=False))
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="Configuration YAML whose robot the log is of (joint names and limits "
                   "checked against its URDF; default: the bundled DIA10 stand-in).")
@click.option("--recover", "recover_to", type=click.Path(dir_okay=False), default=None,
              help="Rewrite every readable message into a new valid log OUT.")
@click.option("--tolerance-ms", type=NON_NEGATIVE, default=20.0, show_default=True,
              help="Joint-state tolerance for the joint coverage check.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def doctor(log: str, config_path: str | None, recover_to: str | None, tolerance_ms: float,
           as_json: bool) -> None:
    """Structural checks of LOG, listed as passed / warned / failed.

    Exit 2 if the values check failed (the log holds values every other command
    refuses as bad input), 1 if another check failed (damage, missing structure).
    """
    from hri_tools.logs.doctor import doctor as run_doctor
    from hri_tools.logs.recover import recover

    model = None
    if config_path is not None:
        from hri_tools import config as cfg
        from hri_tools.robot import load_robot

        model = load_robot(cfg.load(config_path).robot)
    with _progress("checking", not as_json) as cb:
        report = run_doctor(log, cb, round(tolerance_ms * 1e6), model=model)
    if recover_to:
        with _progress("recovering", not as_json) as cb:
            report.recovery = recover(log, recover_to, cb).to_dict()
    if as_json:
        emit_json(report.to_dict())
    else:
        t = Table(title=f"hri doctor {log}")
        for col in ("check", "status", "detail"):
            t.add_column(col)
        for c in report.checks:
            t.add_row(c.name, f"[{_STATUS_STYLE[c.status]}]{c.status}[/]", c.detail)
        console.print(t)
        if report.recovery is not None:
            r = report.recovery
            lost = f"{r['lost']}" if r["lost_exact"] else f"at least {r['lost']}"
            console.print(f"recovered [bold]{r['output']}[/bold]: saved [green]{r['saved']}"
                          f"[/green] messages from {r['chunks_ok']} chunks, lost {lost}"
                          + (f" ({len(r['chunks_bad'])} bad chunks)" if r["chunks_bad"] else "")
                          + f"; source: {r['end']}")
    failure = report.failure()
    if failure is not None:
        raise failure


@click.command()
@writes_outputs(inputs=("src",), files=("out",))
@click.argument("src", type=click.Path())
@click.argument("out", type=click.Path(dir_okay=False))
@click.option("--map", "maps", multiple=True, metavar="OLD=NEW",
              help="Rename a topic (repeatable).")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def convert(src: str, out: str, maps: tuple[str, ...], as_json: bool) -> None:
    """Convert a ROS 1 .bag or ROS 2 bag (sqlite3/mcap) SRC into an hri log OUT.mcap."""
    from hri_tools.logs.convert import convert as run_convert
    from hri_tools.logs.convert import parse_maps

    topic_map = parse_maps(maps)
    with _progress("converting", not as_json) as cb:
        result = run_convert(src, out, topic_map, cb)
    for warning in result.warnings:
        err_console.print(f"hri: warning: {warning}", markup=False, highlight=False,
                          soft_wrap=True)
    if as_json:
        emit_json(result.to_dict())
        return
    t = Table(title=f"{src} -> {out}: {result.messages} messages")
    for col in ("topic", "from", "type", "count", "conversion"):
        t.add_column(col, justify="right" if col == "count" else "left")
    for topic, e in result.topics.items():
        t.add_row(topic, e["from"] if e["from"] != topic else "", e["type"], str(e["count"]),
                  e.get("converted", ""))
    console.print(t)
    for topic, reason in result.skipped.items():
        console.print(f"[yellow]skipped[/yellow] {topic}: {reason}")
