"""The replay's figure set drawn in worker processes, while the caller writes its
other outputs (``replay.mcap``).

Each worker is a fresh interpreter (``python -m hri_tools.replay.figure_workers``:
nothing inherited from the numba, pybullet or open3d state of the replaying
process, and the caller's ``__main__`` is not imported again, as a
multiprocessing spawn would). It starts before the loops and loads matplotlib and
the figure modules while they run; after them it receives its share of
:data:`~hri_tools.replay.figures.NAMES` (:data:`GROUPS`) and the runs (pickled on
its stdin), draws them, and answers the paths or the exception on its stdout. A
figure drawn in a worker is the same file, byte for byte, as one drawn in the
caller: the same builders, rcParams and writer
(:func:`hri_tools.plotting.save_figure`), under the caller's output policy
(:mod:`hri_tools.atomic`). The workers are the caller's children (its CPU time
counts theirs) in their own session: Ctrl-C and SIGTERM are the caller's to
handle, and it ends them (:meth:`FigureWorkers.__exit__`) before its staged
folder is removed."""

from __future__ import annotations

import dataclasses
import os
import pickle
import subprocess
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np

from hri_tools.atomic import _POLICY, OutputPolicy, output_policy
from hri_tools.errors import HriError, InputError
from hri_tools.replay.figures import NAMES, chain_joint_names, plot_replay

if TYPE_CHECKING:
    from hri_tools.replay.run import ReplayRun

#: The figures of each worker: about equal drawing time (exp1 --compare: ≈ 2 s of
#: CPU each, the snapshot alone ≈ 1.2 s).
GROUPS = (("errors", "joint_control", "snapshot"),
          ("ee_position", "distances", "cartesian_control"))


def _warm_up() -> None:
    """A worker's start: load matplotlib, the figure and replay modules and the fonts
    (one tiny figure drawn to memory) before the runs come (≈ 2 s of CPU, while the
    loops run)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    import hri_tools.replay.figure_panels
    import hri_tools.replay.run  # the runs' classes, to unpickle them
    import hri_tools.replay.snapshot_figure
    import hri_tools.robot  # noqa: F401

    fig = Figure(figsize=(1, 1))
    fig.text(0.5, 0.5, "0.1 m")
    FigureCanvasAgg(fig).draw()


def _draw(runs: Sequence[ReplayRun], out_dir: str, names: tuple[str, ...], fmt: str,
          joint_names: tuple[str, ...], policy: OutputPolicy | None) -> list[str]:
    """In a worker: write the figures ``names`` (under the caller's ``policy``)."""
    if policy is None:
        paths = plot_replay(runs, out_dir, fmt=fmt, names=names, joint_names=joint_names)
    else:
        with output_policy(force=policy.force, inputs=policy.inputs):
            paths = plot_replay(runs, out_dir, fmt=fmt, names=names, joint_names=joint_names)
    return [str(p) for p in paths]


def _payload(run: ReplayRun, snapshot: bool) -> ReplayRun:
    """``run`` without the clouds a worker does not draw: none, or (``snapshot``)
    only the one held at the closest approach (the others empty, the indices kept)."""
    clouds: list[np.ndarray] = []
    if snapshot:
        from hri_tools.replay.snapshot_figure import closest_instant

        inst = closest_instant(run)
        keep = inst.frame if inst is not None else -1
        empty = np.empty((0, 3))
        clouds = [c if k == keep else empty for k, c in enumerate(run.obstacle_clouds)]
    return dataclasses.replace(run, obstacle_clouds=clouds, removed_clouds=[])


class WorkerError(HriError):
    """A figure worker ended without an answer (its stderr says why)."""


class FigureWorkers:
    """Worker processes (one per :data:`GROUPS` entry) that draw a replay's figures.

    Use as a context manager, entered before the loops: :meth:`submit` hands them
    the runs and returns a call that waits for the paths (in :data:`NAMES` order).
    Leaving the block on an exception (an interrupt) kills the workers at once."""

    def __init__(self) -> None:
        self._procs = [subprocess.Popen(
            [sys.executable, "-m", __name__], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            start_new_session=True) for _ in GROUPS]

    def __enter__(self) -> FigureWorkers:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for p in self._procs:
            if exc_type is not None:
                p.kill()
            elif p.stdin is not None and not p.stdin.closed:
                p.stdin.close()  # never submitted: the worker ends on end of input
        for p in self._procs:
            p.wait()
            for f in (p.stdin, p.stdout):
                if f is not None:
                    f.close()

    def submit(self, runs: Sequence[ReplayRun], out_dir: str | Path, *, fmt: str
               ) -> Callable[[], list[Path]]:
        """Start drawing every figure of ``runs`` into ``out_dir`` (``fmt``: png, svg
        or pdf); the call returned waits and gives the paths (a worker's exception
        is raised there)."""
        from hri_tools.plotting import check_format

        check_format(fmt)
        joint_names = chain_joint_names(runs[0])
        policy = _POLICY.get()  # the caller's output guard, for the workers' writes
        answers: list[Any] = [None] * len(GROUPS)

        def exchange(k: int, request: bytes) -> None:
            proc = self._procs[k]
            assert proc.stdin is not None and proc.stdout is not None
            try:
                proc.stdin.write(request)
                proc.stdin.close()
                answers[k] = pickle.loads(proc.stdout.read())
            except (OSError, EOFError, pickle.UnpicklingError, TypeError):
                answers[k] = ("error", WorkerError(
                    f"figure worker {proc.pid} ended without an answer (exit "
                    f"{proc.wait()})"))

        threads = [threading.Thread(target=exchange, args=(k, pickle.dumps(
            ([_payload(r, "snapshot" in names) for r in runs], str(out_dir), names, fmt,
             joint_names, policy), protocol=pickle.HIGHEST_PROTOCOL)), daemon=True)
            for k, names in enumerate(GROUPS)]
        for t in threads:
            t.start()

        def wait() -> list[Path]:
            for t in threads:
                t.join()
            got: dict[str, Path] = {}
            for kind, value in answers:
                if kind == "error":
                    raise value
                got.update((Path(p).stem, Path(p)) for p in value)
            return [got[n] for n in NAMES]

        return wait


def _portable(exc: Exception) -> Exception:
    """``exc`` if it survives pickling, else one of its kind that does (its message
    and attributes kept; InputError: exit 2, HriError: exit 1, else WorkerError)."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # a constructor with other arguments than the message
        pass
    kind = next((k for k in (InputError, HriError) if isinstance(exc, k)), WorkerError)
    out = kind(str(exc) if kind is not WorkerError else f"{type(exc).__name__}: {exc}")
    for name in ("path", "topic", "field"):
        if hasattr(exc, name):
            setattr(out, name, getattr(exc, name))
    return out


def _serve() -> None:
    """A worker's life: warm up, read one request on stdin, draw, answer on stdout
    (what the libraries print goes to stderr, not into the answer)."""
    answer = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    _warm_up()
    data = sys.stdin.buffer.read()
    if not data:  # the caller submitted nothing
        return
    try:
        reply: tuple[str, Any] = ("ok", _draw(*pickle.loads(data)))
    except Exception as exc:  # any: handed to the caller, raised there
        reply = ("error", _portable(exc))
    answer.write(pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL))
    answer.close()


if __name__ == "__main__":
    _serve()
