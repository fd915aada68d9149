"""``hri replay``'s outputs: ``metrics.json``, the figure set and ``replay.mcap``
in one folder per log, and a summary over many logs."""

from __future__ import annotations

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
from hri_tools.replay.batch import run_batch
from hri_tools.replay.claims import experiment_claims
from hri_tools.replay.figures import plot_replay
from hri_tools.replay.metrics import comparison, replay_metrics
from hri_tools.replay.output import write_replay_log
from hri_tools.replay.provenance import versions
from hri_tools.replay.run import ReplayError, ReplayOptions, ReplayRun, replay_log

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


def run_job(job: ReplayJob, progress: Callable[[float, float], None] | None = None
            ) -> dict[str, Any]:
    """Replay one log (each variant), write its outputs, return its summary."""
    out = Path(job.out_dir)
    digest = job.config.digest()
    runs: list[tuple[str, ReplayRun]] = []
    seconds: dict[str, float] = {}
    for name, opt in variants(job.options, job.compare, job.config):
        t0 = time.perf_counter()
        run = replay_log(job.log, job.config, opt, progress, keep_clouds=job.mcap)
        seconds[name] = time.perf_counter() - t0
        if job.compare == "methods":
            run.label = name
        runs.append((name, run))
    metrics = {name: replay_metrics(run, digest) for name, run in runs}
    doc: dict[str, Any] = {"versions": versions(), "config_digest": digest,
                           "log": Path(job.log).name, "compare": job.compare,
                           "runs": metrics}
    if len(runs) == 2:
        doc["comparison"] = comparison(metrics[runs[0][0]], metrics[runs[1][0]])
    claims = experiment_claims(runs[0][1].metadata.get("scenario", ""), metrics)
    if claims:  # an experiment's log replayed with and without avoidance
        doc["claims"] = claims
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "metrics.json", _dumps(doc))
    files = ["metrics.json"]
    if job.figures:
        files += [p.name for p in plot_replay([r for _, r in runs], out)]
    if job.mcap:
        name, run = runs[0]
        write_replay_log(run, out / "replay.mcap", digest)
        files.append("replay.mcap")
    first = metrics[runs[0][0]]
    return {"log": job.log, "out_dir": str(out), "files": files,
            "runs": {n: _headline(m) for n, m in metrics.items()},
            "truncated": first["truncated"], "seconds": seconds,
            "replayed_s": first["replayed_s"], **({"claims": claims} if claims else {})}


def _headline(m: dict[str, Any]) -> dict[str, Any]:
    gt = m["ground_truth"] or {}
    lc = m["min_link_clearance"] or {}
    return {"task_completed": m["task_completed"],
            "final_position_error": m["position_error"]["final"],
            "min_link_clearance": lc.get("value"),
            "min_ee_obstacle_distance": m["min_ee_obstacle_distance"],
            "truth_min_robot_obstacle": gt.get("min_robot_obstacle"),
            "regulating_s": m["regulating_s"], "switches": m["switch_count"],
            "local_minima": len(m["local_minima"]), "frames": m["frames"]["processed"],
            "skipped": m["frames"]["skipped"], "isolated_points": m["frames"]["isolated_total"],
            "stopped": m["stopped"]}


def _job_entry(job: ReplayJob) -> dict[str, Any]:
    return run_job(job)


def run_many(jobs: list[ReplayJob], n_jobs: int = 1, dask_address: str | None = None,
             progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Every job, serially, on a process pool or on Dask; results in job order."""
    return run_batch(_job_entry, jobs, jobs=n_jobs, dask_address=dask_address,
                     progress=progress)
