"""``hri replay``'s outputs: ``metrics.json``, the figure set and ``replay.mcap``
in one folder per log, and a summary over many logs."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hri_tools.atomic import write_text
from hri_tools.config import Config
from hri_tools.filtering.shapes import METHODS
from hri_tools.forked import Forked, can_fork, end_all
from hri_tools.replay.batch import run_batch
from hri_tools.replay.claims import experiment_claims
from hri_tools.replay.figure_fork import FigureFork
from hri_tools.replay.metrics import replay_metrics
from hri_tools.replay.metrics_common import SCHEMA_VERSION, comparison, headline
from hri_tools.replay.output import write_replay_log
from hri_tools.replay.provenance import versions
from hri_tools.replay.run import (
    FrameCallback,
    ReplayError,
    ReplayOptions,
    ReplayRun,
    replay_log,
)

COMPARE = ("avoidance", "methods")


def _dumps(data: Any) -> str:
    return json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n"


@dataclass(frozen=True)
class ReplayJob:
    """One log to replay into ``out_dir`` (picklable, for process pools and Dask)."""

    log: str
    out_dir: str
    config: Config
    options: ReplayOptions
    compare: str | None = None
    figures: bool = True
    mcap: bool = True
    figure_format: str = "png"  # png, svg or pdf (hri_tools.plotting.FORMATS)


def variants(options: ReplayOptions, compare: str | None, config: Config
             ) -> list[tuple[str, ReplayOptions]]:
    """The runs of one job: one, or the pair / triple that ``compare`` asks for."""
    if compare is None:
        return [("replay", options)]
    if compare == "avoidance":
        return [("avoidance", dataclasses.replace(options, avoidance=True)),
                ("no_avoidance", dataclasses.replace(options, avoidance=False))]
    if compare == "methods":
        return [(m, dataclasses.replace(options, method=m)) for m in METHODS]
    raise ReplayError(f"--compare: {compare!r} is not one of {', '.join(COMPARE)}")


def _variant(job: ReplayJob, name: str, opt: ReplayOptions,
             progress: Callable[[float, float], None] | None = None,
             on_frame: FrameCallback | None = None) -> tuple[ReplayRun, float]:
    """One variant's run and its wall time (s)."""
    t0 = time.perf_counter()
    # the clouds: the snapshot shows one, replay.mcap each, with the robot's points
    run = replay_log(job.log, job.config, opt, progress, keep_clouds=job.mcap or job.figures,
                     on_frame=on_frame, keep_removed=job.mcap)
    if job.compare == "methods":
        run.label = name
    return run, time.perf_counter() - t0


def replay_variants(job: ReplayJob, progress: Callable[[float, float], None] | None = None,
                    *, on_frame: FrameCallback | None = None
                    ) -> tuple[list[tuple[str, ReplayRun]], dict[str, float]]:
    """Each variant of ``job`` replayed (:func:`variants`), with each one's wall time (s).

    The first runs here (``on_frame`` sees it); with ``--compare``, the others run
    meanwhile in forked children (:class:`hri_tools.forked.Forked`: each the same run,
    bit for bit, as here, tested) when :func:`~hri_tools.forked.can_fork` allows work
    with numba's parallel kernels (before this process has started numba's threads,
    as in a fresh ``hri replay``), else here after it, ``progress`` seeing each."""
    # the method the configuration gives, when not asked for: what the run used
    todo = [(name, dataclasses.replace(opt, method=opt.method or job.config.filter.method))
            for name, opt in variants(job.options, job.compare, job.config)]
    forking = len(todo) > 1 and can_fork(numba_threads=True)
    children: list[Forked] = []
    try:
        if forking:  # inside the try: a fork that fails ends the ones before it
            children += [Forked(_variant, job, name, opt) for name, opt in todo[1:]]
        done = [_variant(job, *todo[0], progress, on_frame)]
        done += [c.result() for c in children] if forking else \
            [_variant(job, name, opt, progress) for name, opt in todo[1:]]
    finally:
        end_all(children)  # after an error: the others (none is left running otherwise)
    runs = [(name, run) for (name, _), (run, _) in zip(todo, done, strict=True)]
    return runs, {name: t for (name, _), (_, t) in zip(todo, done, strict=True)}


def run_job(job: ReplayJob, progress: Callable[[float, float], None] | None = None, *,
            on_frame: FrameCallback | None = None) -> dict[str, Any]:
    """Replay one log (each variant), write its outputs, return its summary;
    ``on_frame`` sees the first variant's frames (the live view)."""
    out = Path(job.out_dir)
    digest = job.config.digest()
    runs, seconds = replay_variants(job, progress, on_frame=on_frame)
    out.mkdir(parents=True, exist_ok=True)
    # the figures are drawn in forked children meanwhile (figure_fork; in-process elsewhere)
    with contextlib.ExitStack() as es:
        figures = es.enter_context(FigureFork([r for _, r in runs], out, fmt=job.figure_format)) \
            if job.figures else None
        doc, metrics, claims = _metrics_document(job, runs, digest)
        write_text(out / "metrics.json", _dumps(doc))
        files = ["metrics.json"]
        if job.mcap:
            write_replay_log(runs, out / "replay.mcap", digest)
        if figures is not None:
            files += [p.name for p in figures.wait()]
        if job.mcap:
            files.append("replay.mcap")
    first = metrics[runs[0][0]]
    return {"log": job.log, "out_dir": str(out), "files": files,
            "runs": {n: _headline(m) for n, m in metrics.items()},
            "truncated": first["truncated"], "seconds": seconds,
            "notes": sorted({n for _, r in runs for n in r.notes}),
            "replayed_s": first["duration_s"], **({"claims": claims} if claims else {})}


def _metrics_document(job: ReplayJob, runs: list[tuple[str, ReplayRun]], digest: str
                      ) -> tuple[dict[str, Any], dict[str, Any], list[Any]]:
    """``metrics.json``'s document, each run's metrics and the experiment's claims."""
    metrics = {name: replay_metrics(run, config=job.config) for name, run in runs}
    scenario = runs[0][1].metadata.get("scenario") or None
    doc: dict[str, Any] = {"document": "metrics", "schema_version": SCHEMA_VERSION,
                           "command": "replay", "versions": versions(),
                           "config_digest": digest, "log": Path(job.log).name,
                           "scenario": scenario, "compare": job.compare, "runs": metrics}
    if scenario is None:
        doc["scenario_null_reason"] = "the log's metadata names no scenario"
    compared = comparison(metrics)
    if compared is not None:
        doc["comparison"] = compared
    claims = experiment_claims(scenario or "", metrics)
    if claims:  # an experiment's log replayed with and without avoidance
        doc["claims"] = claims
    return doc, metrics, claims


def _headline(m: dict[str, Any]) -> dict[str, Any]:
    """A run's row of the summary (docs/metrics.md, summary): the headline fields,
    the frames and how the run ended."""
    f = m["frames"] or {}
    return headline(m) | {"frames_processed": f.get("processed"),
                          "frames_skipped": f.get("skipped"),
                          "isolated_points": f.get("isolated_total"),
                          "stopped": m["stopped"], "truncated": m["truncated"]}


def _job_entry(job: ReplayJob) -> dict[str, Any]:
    return run_job(job)


def run_many(jobs: list[ReplayJob], n_jobs: int = 1, dask_address: str | None = None,
             progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Every job, serially, on a process pool or on Dask; results in job order."""
    return run_batch(_job_entry, jobs, jobs=n_jobs, dask_address=dask_address,
                     progress=progress)


#: The summary's columns beyond the headline fields: key → (unit, what it is).
SUMMARY_EXTRA: dict[str, tuple[str, str]] = {
    "frames_processed": ("", "depth frames processed"),
    "frames_skipped": ("", "depth frames skipped"),
    "isolated_points": ("", "isolated points dropped"),
    "stopped": ("", "why the controller stopped (empty: it did not)"),
    "truncated": ("", "what was lost of a truncated log (empty: read whole)"),
}


def summary_document(results: list[dict[str, Any]]) -> dict[str, Any]:
    """The summary over many logs (``summary.json``; schema: ``metrics.schema.json``,
    summary): one row per log × run, named columns with their units."""
    from hri_tools.replay.metrics_common import HEADLINE

    cols = {"log": ("", "the log's file name"), "run": ("", "the run's name"),
            "out_dir": ("", "the log's output folder")} | HEADLINE | SUMMARY_EXTRA
    rows = []
    for r in results:
        for name, h in r["runs"].items():
            rows.append({"log": Path(r["log"]).name, "run": name,
                         "out_dir": Path(r["out_dir"]).name} | h)
    return {"document": "summary", "schema_version": SCHEMA_VERSION, "command": "replay",
            "columns": [{"name": k, "unit": u, "description": d} for k, (u, d) in cols.items()],
            "rows": rows}


def _csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


def write_summary(folder: str | Path, doc: dict[str, Any]) -> list[Path]:
    """Write ``summary.json`` and ``summary.csv`` (the same rows; the CSV header names
    each column with its unit in the name, an empty cell is null) into ``folder``,
    each atomically."""
    import csv
    import io

    folder = Path(folder)
    names = [c["name"] for c in doc["columns"]]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in doc["rows"]:
        w.writerow([_csv_cell(row.get(n)) for n in names])
    return [write_text(folder / "summary.json", _dumps(doc)),
            write_text(folder / "summary.csv", buf.getvalue())]
