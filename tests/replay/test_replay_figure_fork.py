"""Figures drawn in forked children (``replay/figure_fork.py``): the same bytes as in
the caller, in :data:`NAMES` order; a child's exception, crash or kill reaches the
caller as one error; Ctrl-C is the caller's (the children ignore it); ``kill`` leaves
no temporary file; ``HRI_FORK=0`` draws in the caller."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from hri_tools import forked
from hri_tools.atomic import atomic_path
from hri_tools.errors import InputError
from hri_tools.forked import ChildError, can_fork
from hri_tools.replay import figure_fork
from hri_tools.replay.figure_fork import GROUPS, FigureFork
from hri_tools.replay.figures import NAMES, plot_replay
from hri_tools.replay.run import ReplayOptions, replay_log

pytestmark = pytest.mark.skipif(not can_fork(), reason="figure children fork on Linux only")


@pytest.fixture(scope="module")
def runs(circle_log):
    """The first second of exp3, the clouds kept (the snapshot's): one run (the figures
    of two are test_replay_figures.py's)."""
    return [replay_log(circle_log, options=ReplayOptions(end=1.0), keep_clouds=True)]


def test_groups_cover_every_figure_once():
    drawn = [n for g in GROUPS for n in g]
    assert sorted(drawn) == sorted(NAMES)


def test_forked_figures_are_the_callers_bytes(runs, tmp_path):
    here = plot_replay(runs, tmp_path / "here")
    with FigureFork(runs, tmp_path / "forked") as figs:
        assert figs.forked
        paths = figs.wait()
    assert [p.stem for p in paths] == list(NAMES)
    for a, b in zip(here, paths, strict=True):
        assert a.name == b.name
        assert a.read_bytes() == b.read_bytes(), a.name
    assert sorted(os.listdir(tmp_path / "forked")) == sorted(p.name for p in paths)


def test_a_subset_and_svg(runs, tmp_path):
    with FigureFork(runs, tmp_path, fmt="svg", names=("errors", "ee_position")) as figs:
        paths = figs.wait()
    assert [p.name for p in paths] == ["ee_position.svg", "errors.svg"]  # NAMES order
    assert all(p.read_bytes().lstrip().startswith(b"<?xml") for p in paths)


def test_without_fork_the_caller_draws_the_same(runs, tmp_path, monkeypatch):
    monkeypatch.setenv(forked.ENV, "0")
    assert not can_fork()
    with FigureFork(runs, tmp_path / "a", names=("errors",)) as figs:
        assert not figs.forked
        (a,) = figs.wait()
    monkeypatch.delenv(forked.ENV)
    with FigureFork(runs, tmp_path / "b", names=("errors",)) as figs:
        assert figs.forked
        (b,) = figs.wait()
    assert a.read_bytes() == b.read_bytes()


class _OddError(InputError):
    """An error whose constructor does not take its message (not picklable as is)."""

    def __init__(self, n: int, where: str) -> None:
        super().__init__(f"bad figure input {n} in {where}")
        self.field = "figure"


def test_a_childs_error_is_raised_in_the_caller(runs, tmp_path, monkeypatch):
    def fails(*a, **k):
        raise _OddError(7, "errors")

    monkeypatch.setattr(figure_fork, "plot_replay", fails)  # copied into the children
    figs = FigureFork(runs, tmp_path)
    pids = figs.pids
    with pytest.raises(InputError) as err:
        figs.wait()
    assert str(err.value) == "bad figure input 7 in errors"  # once, not re-wrapped
    assert err.value.field == "figure"
    for pid in pids:  # the other child ended and reaped too
        with pytest.raises(ChildProcessError):
            os.waitpid(pid, os.WNOHANG)


def test_a_child_that_dies_is_an_error_naming_it(runs, tmp_path, monkeypatch):
    def dies(*a, **k):
        os.kill(os.getpid(), signal.SIGKILL)

    monkeypatch.setattr(figure_fork, "plot_replay", dies)
    figs = FigureFork(runs, tmp_path)
    with pytest.raises(ChildError, match=r"ended without an answer \(signal 9\)"):
        figs.wait()


def _hangs(runs, out_dir, *, names, **k):
    """Open a temporary file for the first figure, then wait (to be killed)."""
    with atomic_path(Path(out_dir) / f"{names[0]}.png") as tmp:
        tmp.write_bytes(b"partial")
        time.sleep(60)
    return []


def test_kill_ends_the_children_and_leaves_no_temporary_file(runs, tmp_path, monkeypatch):
    monkeypatch.setattr(figure_fork, "plot_replay", _hangs)
    figs = FigureFork(runs, tmp_path)
    pids = figs.pids
    deadline = time.monotonic() + 20
    while len(os.listdir(tmp_path)) < len(GROUPS) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert len(os.listdir(tmp_path)) == len(GROUPS)  # each child holds a temporary file
    t0 = time.monotonic()
    figs.kill()
    assert time.monotonic() - t0 < 4  # SIGTERM ended them, not the SIGKILL after 5 s
    assert os.listdir(tmp_path) == []
    for pid in pids:
        with pytest.raises(ChildProcessError):
            os.waitpid(pid, os.WNOHANG)  # reaped


def test_an_exception_in_the_block_kills_the_children(runs, tmp_path, monkeypatch):
    monkeypatch.setattr(figure_fork, "plot_replay", _hangs)
    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="elsewhere"), FigureFork(runs, tmp_path) as figs:
        pids = figs.pids
        raise RuntimeError("an error elsewhere")
    assert time.monotonic() - t0 < 4  # ended at once, not waited for (they sleep 60 s)
    for pid in pids:
        with pytest.raises(ChildProcessError):
            os.waitpid(pid, os.WNOHANG)


def test_ctrl_c_is_the_callers_the_children_draw_on(runs, tmp_path):
    with FigureFork(runs, tmp_path, names=("errors", "ee_position")) as figs:
        for pid in figs.pids:
            os.kill(pid, signal.SIGINT)
        paths = figs.wait()
    assert [p.name for p in paths] == ["ee_position.png", "errors.png"]
