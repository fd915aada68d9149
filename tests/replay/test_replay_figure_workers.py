"""The figure workers: the same files, byte for byte, as the figures drawn in the
caller; a worker's error raised in the caller; workers ended on an exception."""

from __future__ import annotations

import hashlib

import pytest

from hri_tools.atomic import output_policy
from hri_tools.config import Config
from hri_tools.errors import InputError
from hri_tools.replay.figure_workers import GROUPS, FigureWorkers
from hri_tools.replay.figures import NAMES, plot_replay
from hri_tools.replay.run import ReplayOptions, replay_log


@pytest.fixture(scope="module")
def runs(circle_log):
    return [replay_log(circle_log, Config(), ReplayOptions(avoidance=av), keep_clouds=True)
            for av in (True, False)]


def _digests(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir()}


def test_groups_cover_every_figure_once():
    assert sorted(n for g in GROUPS for n in g) == sorted(NAMES)


def test_workers_write_the_same_bytes_as_the_caller(runs, tmp_path):
    here, there = tmp_path / "caller", tmp_path / "workers"
    paths = plot_replay(runs, here)
    with FigureWorkers() as pool:
        got = pool.submit(runs, there, fmt="png")()
    assert [p.name for p in got] == [p.name for p in paths] == [f"{n}.png" for n in NAMES]
    assert _digests(there) == _digests(here)


def test_a_workers_error_is_raised_in_the_caller(runs, tmp_path):
    (tmp_path / "errors.png").write_bytes(b"old")
    with pytest.raises(InputError, match=r"errors\.png"), FigureWorkers() as pool, \
            output_policy(force=False):  # the caller's guard holds in the workers
        pool.submit(runs, tmp_path, fmt="png")()
    assert (tmp_path / "errors.png").read_bytes() == b"old"  # an OutputError: exit 2


def test_workers_are_ended_on_an_exception(tmp_path):
    with pytest.raises(KeyboardInterrupt), FigureWorkers() as pool:
        procs = list(pool._procs)
        raise KeyboardInterrupt
    assert all(p.returncode is not None for p in procs)
