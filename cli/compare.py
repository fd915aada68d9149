"""``hri compare DIR_A DIR_B``: the differences between two runs' metrics."""

from __future__ import annotations

from pathlib import Path

import click
from rich.table import Table

from cli.common import console, emit_json, writes_outputs


def _fmt(v: object, unit: str = "") -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if unit == "m":
            return f"{v * 1e3:.3f} mm"
        return f"{v:.4g}" + (f" {unit}" if unit else "")
    return str(v) + (f" {unit}" if unit else "")


def _short(v: object) -> str:
    text = "-" if v is None else str(v)
    return text if len(text) <= 60 else text[:57] + "..."


@click.command("compare")
@writes_outputs(inputs=("dir_a", "dir_b"), folders=("out_dir",))
@click.argument("dir_a", type=click.Path(file_okay=False))
@click.argument("dir_b", type=click.Path(file_okay=False))
@click.option("-o", "--output", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Write compare.json and the figure of the differences here.")
@click.option("--figure-format", type=click.Choice(["png", "svg", "pdf"]), default="png",
              show_default=True, help="Format of the figure.")
@click.option("--json", "as_json", is_flag=True, help="Print the comparison as JSON.")
def compare_cmd(dir_a: str, dir_b: str, out_dir: str | None, figure_format: str,
                as_json: bool, force: bool) -> None:
    """The differences between two runs: the metrics of two output folders of hri
    replay or hri simulate (A, B, B − A, B / A) and the settings that differ."""
    from hri_tools.atomic import staged_folders, write_text
    from hri_tools.replay.compare_runs import compare_runs, plot_differences

    result, a, b = compare_runs(dir_a, dir_b)
    data = result.to_dict()
    if out_dir is not None:
        import json

        with staged_folders([out_dir], force=force) as staged:
            d = staged[Path(out_dir)]
            write_text(d / "compare.json", json.dumps(data, indent=2, sort_keys=True,
                                                       allow_nan=False) + "\n")
            fig = plot_differences(result, a, b, d, fmt=figure_format)
        data["files"] = [str(Path(out_dir) / "compare.json"), str(Path(out_dir) / fig.name)]
    if as_json:
        emit_json(data)
        return
    for pair in result.pairs:
        t = Table(title=f"A {dir_a} ({pair.run_a})  vs  B {dir_b} ({pair.run_b})")
        for col in ("metric", "A", "B", "B − A", "B / A"):
            t.add_column(col, justify="left" if col == "metric" else "right")
        for f in pair.fields:
            ratio = "-" if f.ratio is None else f"{f.ratio:.3f}"
            t.add_row(f.description, _fmt(f.a, f.unit),
                      _fmt(f.b, f.unit), _fmt(f.difference, f.unit), ratio)
        console.print(t)
    if result.settings:
        t = Table(title="Settings that differ")
        for col in ("run", "setting", "A", "B"):
            t.add_column(col, overflow="fold")
        for s in result.settings:
            t.add_row(s.run or "(folder)", s.key, _short(s.a), _short(s.b))
        console.print(t)
    else:
        console.print("the two runs were made with the same settings")
    if out_dir is not None:
        console.print(f"wrote {', '.join(data['files'])}")
