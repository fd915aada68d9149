"""``hri simulate``'s library side: run a scenario with and/or without avoidance,
write ``metrics.json`` and the figure set."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hri_tools.atomic import write_text
from hri_tools.config import Config
from hri_tools.replay.metrics_common import SCHEMA_VERSION, comparison
from hri_tools.replay.provenance import versions
from hri_tools.replay.sim_figures import plot_run_figures
from hri_tools.replay.sim_metrics import run_claims, run_metrics
from hri_tools.replay.simulate import SimulateError, plant_for, run_scenario
from hri_tools.sim.scenarios import load_scenario

MODES = ("avoidance", "no_avoidance", "compare")


def simulate(scenario: str, out_dir: str | Path, *, mode: str = "avoidance",
             config: Config | None = None, duration: float | None = None,
             figures: bool = True, figure_format: str = "png", plant: str | None = None,
             progress: Callable[[str, int, int], None] | None = None) -> dict[str, Any]:
    """Run ``scenario`` (``mode``: with avoidance, without, or both) on ``plant``
    (see :func:`~hri_tools.replay.simulate.plant_for`) and write
    ``out_dir/metrics.json`` (+ the figures, as ``figure_format``: png, svg or pdf).
    Returns the metrics (with the time series).

    Without avoidance both repulsive fields and Algorithm I are off; the §3.4
    tracking → regulation switch stays as the scenario sets it (it is part of
    the task), so that ``compare`` isolates the fields."""
    if mode not in MODES:
        raise SimulateError(f"simulate: mode {mode!r} is not one of {', '.join(MODES)}")
    sc = load_scenario(scenario)
    plant = plant_for(sc, plant)
    flags = {"avoidance": [True], "no_avoidance": [False], "compare": [True, False]}[mode]
    runs = []
    for av in flags:
        label = "avoidance" if av else "no_avoidance"
        cb = (lambda d, t, label=label: progress(label, d, t)) if progress else None
        runs.append(run_scenario(sc, avoidance=av, config=config, duration=duration,
                                 plant=plant, progress=cb))
    metrics = {"avoidance" if r.avoidance else "no_avoidance":
               run_metrics(r, chain=sc.chain, config=config) for r in runs}
    cfg = config if config is not None else Config()
    out: dict[str, Any] = {"document": "metrics", "schema_version": SCHEMA_VERSION,
                           "command": "simulate", "versions": versions(),
                           "config_digest": cfg.digest(), "log": None,
                           "log_null_reason": "a simulation reads no log",
                           "scenario": sc.name, "scenario_description": sc.description,
                           "scenario_source": sc.source,
                           "compare": "avoidance" if mode == "compare" else None,
                           "runs": metrics}
    if mode == "compare":
        out["comparison"] = comparison(metrics)
        out["claims"] = run_claims(sc.name, metrics)  # this row's own (others: script)
    out_dir = Path(out_dir)
    out["figures"] = ([p.name for p in plot_run_figures(runs, out_dir, fmt=figure_format)]
                      if figures else [])
    write_text(out_dir / "metrics.json",
               json.dumps(out, indent=2, sort_keys=True, allow_nan=False) + "\n")
    return out


def summary(metrics: dict[str, Any]) -> dict[str, Any]:
    """``metrics`` without the time series (for ``--json`` and tables)."""
    out = dict(metrics)
    out["runs"] = {k: {kk: vv for kk, vv in v.items() if kk != "series"}
                   for k, v in metrics["runs"].items()}
    return out
