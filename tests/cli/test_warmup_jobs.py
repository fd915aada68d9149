"""``python -m cli.warmup --jobs N``: the step groups side by side, each step once, in
:data:`~hri_tools.warmup.STEPS` order within its group; bad ``--jobs`` is one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from hri_tools import warmup
from hri_tools.errors import InputError

ROOT = Path(__file__).resolve().parents[2]


def test_groups_hold_every_step_once() -> None:
    flat = [s for g in warmup.GROUPS for s in g]
    assert sorted(flat) == sorted(warmup.STEPS)


def test_step_groups() -> None:
    every = tuple(warmup.STEPS)
    assert warmup.step_groups(every, 1) == [every]
    assert warmup.step_groups(every, 2) == [tuple(s for s in every if s in g)
                                            for g in warmup.GROUPS]
    assert warmup.step_groups(every, 8) == warmup.step_groups(every, 2)
    assert warmup.step_groups(("filter", "record"), 2) == [("record", "filter")]
    assert warmup.step_groups(("logs", "simulate"), 2) == [("logs",), ("simulate",)]
    assert warmup.step_groups((), 2) == []
    with pytest.raises(InputError, match="unknown step 'nope'"):
        warmup.step_groups(("nope",), 2)


def test_two_processes_each_say_their_step() -> None:
    r = subprocess.run([sys.executable, "-m", "cli.warmup", "--jobs", "2", "--step", "logs",
                        "--step", "simulate"], capture_output=True, text=True, cwd=ROOT,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert sum(line.startswith("hri warm-up: [1/1] logs: ") for line in lines) == 1
    assert sum(line.startswith("hri warm-up: [1/1] simulate: ") for line in lines) == 1
    assert lines[-1].startswith("hri warm-up: done in ") and "(2 processes)" in lines[-1]


def test_bad_jobs_is_one_line_exit_2() -> None:
    r = subprocess.run([sys.executable, "-m", "cli.warmup", "--jobs", "0"],
                       capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip() == "hri warm-up: error: --jobs 0: must be at least 1"


def test_a_blind_warm_up_replay_fails_loudly() -> None:
    """A replay that saw no obstacle, or computed no ground truth, would leave kernels
    to compile on the first real run: the warm-up refuses it, naming the run."""
    def summary(clear: float | None, truth: float | None) -> dict:
        return {"log": "exp1.mcap", "runs": {"avoidance": {
            "min_link_clearance_m": clear, "true_min_robot_obstacle_distance_m": truth}}}

    warmup._check_obstacles(summary(0.1, 0.2), "replay")
    with pytest.raises(warmup.WarmupError, match=r"replay \(avoidance\) saw no obstacle"):
        warmup._check_obstacles(summary(None, 0.2), "replay")
    with pytest.raises(warmup.WarmupError, match=r"\(avoidance\) computed no ground-truth"):
        warmup._check_obstacles(summary(0.1, None), "replay")
