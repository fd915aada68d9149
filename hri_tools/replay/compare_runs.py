"""Two runs side by side (``hri compare DIR_A DIR_B``): the output folders of
``hri replay`` or ``hri simulate`` (their ``metrics.json``, schema
``metrics.schema.json``), each headline number as A, B, B − A and B / A, and the
settings in which they differ (options, terms, task, configuration, versions).

Runs are paired by name (``avoidance`` with ``avoidance``, ``replay`` with
``replay``, ...); two folders of one run each pair those two runs whatever their
names. A figure (:func:`plot_differences`) draws the paired runs' distance curves
from their series and the differences B − A of the headline distances.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from hri_tools import yaml_io
from hri_tools.errors import InputError
from hri_tools.replay.metrics_common import HEADLINE, r12
from hri_tools.replay.metrics_schema import NOT_STRICT, non_finite, token, validate

METRICS = "metrics.json"
#: Top-level keys of metrics.json that describe how a folder was made.
DOC_SETTINGS = ("command", "log", "scenario", "compare", "config_digest", "versions")
#: Keys of a run that describe how it was made.
RUN_SETTINGS = ("label", "options", "task", "terms", "chain", "control", "dt_s", "start_s",
                "extrinsics")


class CompareError(InputError):
    """A folder cannot be compared: ``.path`` the folder or file, ``.field`` the
    JSON path of the value at fault (None: the whole file), ``.reason`` why."""

    def __init__(self, path: str | Path, reason: str, *, field: str | None = None) -> None:
        super().__init__(f"{path}: {field + ': ' if field else ''}{reason}")
        self.path = str(path)
        self.field = field
        self.reason = reason


@dataclass(frozen=True)
class FieldDifference:
    """One headline field of a pair of runs: A, B, B − A and B / A (null with a
    reason when undefined), in ``unit``."""

    field: str
    unit: str
    description: str
    a: float | int | bool | None
    b: float | int | bool | None
    difference: float | int | None
    ratio: float | None
    difference_null_reason: str | None = None
    ratio_null_reason: str | None = None


@dataclass(frozen=True)
class SettingDifference:
    """A setting (dotted key: ``options.method``, ``versions.numpy``) that differs;
    ``run`` is the pair it belongs to (None: the folder's)."""

    key: str
    a: Any
    b: Any
    run: str | None = None


@dataclass(frozen=True)
class RunPair:
    """Run ``run_a`` of folder A against run ``run_b`` of folder B."""

    run_a: str
    run_b: str
    fields: list[FieldDifference]


@dataclass
class RunComparison:
    """``hri compare``'s result (``to_dict`` for ``--json``)."""

    dir_a: str
    dir_b: str
    schema_version: int
    pairs: list[RunPair] = field(default_factory=list)
    settings: list[SettingDifference] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


def load_metrics(folder: str | Path, *, max_bytes: int = yaml_io.MAX_BYTES) -> dict[str, Any]:
    """The ``metrics.json`` of an output folder, read as strict UTF-8 up to
    ``max_bytes`` (bytes; :func:`hri_tools.yaml_io.read_text`, the YAML files' cap),
    parsed as strict JSON (a ``NaN``, ``Infinity`` or ``-Infinity`` token is an error
    naming its field) and a metrics document (``document: "metrics"``); not yet
    validated against the schema."""
    folder = Path(folder)
    if not folder.is_dir():
        raise CompareError(folder, "no such folder (an output folder of hri replay or "
                                   "hri simulate)")
    path = folder / METRICS
    if not path.is_file():
        raise CompareError(folder, f"no {METRICS}: not an output folder of hri replay or "
                                   "hri simulate")
    try:
        text = yaml_io.read_text(path, max_bytes=max_bytes)
    except yaml_io.YamlError as exc:
        raise CompareError(path, exc.reason) from None
    try:
        doc = json.loads(text)  # NaN / Infinity tokens give floats: refused below
    except json.JSONDecodeError as exc:
        raise CompareError(path, f"not JSON: {exc}") from None
    bad = non_finite(doc)
    if bad is not None:
        raise CompareError(path, f"{token(bad.value)} is {NOT_STRICT}", field=bad.field)
    if not isinstance(doc, dict):
        raise CompareError(path, "not a metrics document (a JSON object)")
    kind = doc.get("document")
    if kind == "summary":
        raise CompareError(path, "a summary over many logs (document: summary), not one "
                                 "folder's metrics: compare the folders of two of its logs "
                                 "(DIR/<log name>)", field="$.document")
    if kind != "metrics":
        raise CompareError(path, f"document is {kind!r}, not 'metrics': not the metrics of "
                                 "hri replay or hri simulate", field="$.document")
    return doc


def _flat(value: Any, prefix: str) -> dict[str, Any]:
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k in sorted(value):
            out |= _flat(value[k], f"{prefix}.{k}" if prefix else str(k))
        return out
    return {prefix: value}


def _settings(a: dict[str, Any], b: dict[str, Any], keys: tuple[str, ...],
              run: str | None) -> list[SettingDifference]:
    fa = _flat({k: a.get(k) for k in keys}, "")
    fb = _flat({k: b.get(k) for k in keys}, "")
    return [SettingDifference(k, fa.get(k), fb.get(k), run)
            for k in sorted(set(fa) | set(fb)) if fa.get(k) != fb.get(k)]


def _field(key: str, ma: dict[str, Any], mb: dict[str, Any]) -> FieldDifference:
    unit, what = HEADLINE[key]
    a, b = ma.get(key), mb.get(key)
    diff = ratio = None
    diff_why = ratio_why = None
    if isinstance(a, bool) or isinstance(b, bool):
        diff_why = ratio_why = "not a number (a yes/no field)"
    elif a is None or b is None:
        which = " and ".join(w for w, v in (("A", a), ("B", b)) if v is None)
        diff_why = ratio_why = f"not measured in {which}"
    else:
        diff = b - a if isinstance(a, int) and isinstance(b, int) else r12(b - a)
        if diff is None:
            diff_why = "B − A is not a finite number (overflow)"
        if a == 0:
            ratio_why = "A is 0"
        else:
            ratio = r12(b / a)
            if ratio is None:
                ratio_why = "B / A is not a finite number (overflow)"
    return FieldDifference(key, unit, what, a, b, diff, ratio, diff_why, ratio_why)


def _pairs(ra: dict[str, Any], rb: dict[str, Any], dir_a: Path, dir_b: Path
           ) -> list[tuple[str, str]]:
    common = [n for n in ra if n in rb]
    if common:
        return [(n, n) for n in common]
    if len(ra) == 1 and len(rb) == 1:
        return [(next(iter(ra)), next(iter(rb)))]
    raise CompareError(dir_b, f"no run in common with {dir_a} (A has {', '.join(ra)}; "
                              f"B has {', '.join(rb)})")


def compare_runs(dir_a: str | Path, dir_b: str | Path) -> tuple[RunComparison,
                                                                   dict[str, Any],
                                                                   dict[str, Any]]:
    """Compare the output folders ``dir_a`` and ``dir_b``; returns the comparison and
    both metrics documents. A folder without ``metrics.json``, a document that does
    not follow the schema, or two schema versions raise :class:`CompareError`
    (or :class:`~hri_tools.replay.metrics_schema.MetricsSchemaError`)."""
    dir_a, dir_b = Path(dir_a), Path(dir_b)
    a, b = load_metrics(dir_a), load_metrics(dir_b)
    va, vb = a.get("schema_version"), b.get("schema_version")
    if va != vb:
        raise CompareError(dir_b / METRICS, f"schema version {vb!r}, but {dir_a / METRICS} "
                                            f"has {va!r}: regenerate one of them")
    validate(a, dir_a / METRICS)
    validate(b, dir_b / METRICS)
    out = RunComparison(str(dir_a), str(dir_b), int(va),
                        settings=_settings(a, b, DOC_SETTINGS, None))
    for na, nb in _pairs(a["runs"], b["runs"], dir_a, dir_b):
        ma, mb = a["runs"][na], b["runs"][nb]
        out.pairs.append(RunPair(na, nb, [_field(k, ma, mb) for k in HEADLINE]))
        out.settings += _settings(ma, mb, RUN_SETTINGS, na if na == nb else f"{na}/{nb}")
    return out, a, b


#: The distance curves drawn from each run's series: series key → label.
CURVES = {"min_link_clearance_m": "link clearance",
          "true_min_robot_obstacle_distance_m": "true robot-obstacle",
          "true_min_chain_obstacle_distance_m": "true chain-obstacle"}


def _series(run: dict[str, Any], key: str) -> tuple[Any, Any]:
    """(t (s), values (m), NaN for null) of one distance series of a run."""
    import numpy as np

    s = run["series"]
    t = np.asarray(s["true_t_s"] if key.startswith("true_") else s["t_s"], dtype=float)
    y = np.array([np.nan if v is None else v for v in s[key]], dtype=float)
    return (t, y) if len(t) == len(y) else (t[:0], y[:0])


#: The longest folder name the figure's title shows whole (9 pt text, 7 in wide).
TITLE_CHARS = 90


def _shown(folder: str, limit: int = TITLE_CHARS) -> str:
    """``folder`` as the figure's title names it: whole if at most ``limit`` characters,
    else ``…/`` and as many of its last components as fit (at least the last)."""
    if len(folder) <= limit:
        return folder
    parts = Path(folder).parts
    k = len(parts) - 1
    while k > 1 and len(str(Path(*parts[k - 1:]))) + 2 <= limit:
        k -= 1
    return "…/" + str(Path(*parts[k:]))



def plot_differences(result: RunComparison, a: dict[str, Any], b: dict[str, Any],
                     out_dir: str | Path, *, fmt: str = "png") -> Path:
    """``differences.<fmt>`` in ``out_dir``, a row per pair: B − A of each
    headline length (mm, a bar each); the runs' distance curves (m over s, from
    their series: link clearance, true robot- and chain-obstacle distances); and
    their difference B − A over time (mm; when both runs sampled the same
    instants). Fixed margins (:class:`figure_style.Margins`), no layout engine."""
    import numpy as np

    from hri_tools.replay import figure_style as fs

    lengths = [k for k, (u, _) in HEADLINE.items() if u == "m"]
    with fs.style():
        n = len(result.pairs)
        # every row has its x labels and titles: room for both between rows
        # the headline lengths first, their names (a fixed set, the longest 1.47 in at
        # 6 pt) in the left margin; every row has its x labels and titles
        fig, axes = fs.figure(n, 3, height=2.4 * n + 0.15, sharex=False,
                              margins=fs.Margins(top=0.65, left=1.7, hspace=0.62,
                                                 wspace=0.62),
                              gridspec_kw={"width_ratios": (0.7, 1.0, 1.0)})
        styles = fs.run_styles(["A", "B"])
        fs.suptitle(fig, f"A = {_shown(result.dir_a)}\nB = {_shown(result.dir_b)}")
        for row, pair in enumerate(result.pairs):
            ra, rb = a["runs"][pair.run_a], b["runs"][pair.run_b]
            bx, ax, dx = axes[row]
            drawn = diffed = False
            for k, (key, label) in enumerate(CURVES.items()):
                ls = fs.LINESTYLES[k % len(fs.LINESTYLES)]
                (ta, ya), (tb, yb) = _series(ra, key), _series(rb, key)
                for t, y, rs in ((ta, ya, styles[0]), (tb, yb, styles[1])):
                    if fs.has_data(y):
                        ax.plot(t, y, color=rs.color, ls=ls, lw=1.0, label=f"{label}, {rs.label}")
                        drawn = True
                if len(ta) and np.array_equal(ta, tb) and fs.has_data(yb - ya):
                    dx.plot(ta, 1e3 * (yb - ya), color=fs.PALETTE[2 + k], ls=ls, lw=1.0,
                            label=label)
                    diffed = True
            title = (f"distances: A {pair.run_a}, B {pair.run_b}" if pair.run_a != pair.run_b
                     else f"distances: {pair.run_a}")
            if drawn:
                fs.contact(ax)
                ax.set(xlabel="t (s)", ylabel="distance (m)", title=title)
                fs.legend(ax, fontsize=6, loc="best")
            else:
                fs.no_data(ax, "no distance series in either run")
            if diffed:
                dx.axhline(0.0, color="0.2", lw=0.6)
                dx.set(xlabel="t (s)", ylabel="B − A (mm)", title="difference over time")
                fs.legend(dx, fontsize=6, loc="best")
            else:
                fs.no_data(dx, "no series at the same instants in both runs")
            rows = [f for f in pair.fields if f.field in lengths and f.difference is not None]
            if rows:
                y = np.arange(len(rows))
                v = np.array([1e3 * float(f.difference) for f in rows])
                bx.barh(y, v, color=[fs.PALETTE[0] if x >= 0 else fs.PALETTE[1] for x in v])
                bx.set_yticks(y, [f.field.removesuffix("_m") for f in rows], fontsize=6)
                bx.axvline(0.0, color="0.2", lw=0.6)
                bx.set(xlabel="B − A (mm)", title="headline lengths")
                bx.invert_yaxis()
            else:
                fs.no_data(bx, "no length measured in both runs")
        return fs.save(fig, out_dir, "differences", fmt)
