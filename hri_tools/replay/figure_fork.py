"""The replay's figure set drawn in forked children while the caller writes its
other outputs (``metrics.json``, ``replay.mcap``).

Each child (:class:`hri_tools.forked.Forked`, taken after the loops: it holds the
runs already) loads matplotlib and draws its share of
:data:`~hri_tools.replay.figures.NAMES` (:data:`GROUPS`) through the same builders,
rcParams and writer (:func:`hri_tools.plotting.save_figure`) under the caller's
output policy, and answers the paths. A figure drawn in a child is the same file,
byte for byte, as one drawn in the caller (tested). A child touches neither pybullet
nor numba nor the caller's console: only matplotlib, numpy and its figures' files.
Where :func:`~hri_tools.forked.can_fork` says no (not Linux, or ``HRI_FORK=0``),
:meth:`FigureFork.wait` draws them in the caller, in :data:`NAMES` order: the same
files."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

from hri_tools.forked import Forked, can_fork, end_all
from hri_tools.replay.figures import NAMES, chain_joint_names, plot_replay

if TYPE_CHECKING:
    from hri_tools.replay.run import ReplayRun

#: The figures of each child, about equal drawing time (exp1 ``--compare``: the
#: snapshot ≈ 0.5 s, the others 0.2-0.4 s each).
GROUPS = (("errors", "joint_control", "snapshot"),
          ("ee_position", "distances", "cartesian_control"))


def _draw(runs: Sequence[ReplayRun], out_dir: Path, names: tuple[str, ...], fmt: str,
          joint_names: tuple[str, ...]) -> list[str]:
    """In a child: write the figures ``names``; their paths."""
    return [str(p) for p in plot_replay(runs, out_dir, fmt=fmt, names=names,
                                        joint_names=joint_names)]


class FigureFork:
    """The figures ``names`` of ``runs`` into ``out_dir`` (``fmt``: png, svg or pdf),
    drawn by one forked child per :data:`GROUPS` entry from construction on
    (``fork``: None asks :func:`~hri_tools.forked.can_fork`).

    Use as a context manager: :meth:`wait` gives the paths in :data:`NAMES` order
    (a child's exception is raised there); leaving the block on an exception ends
    the children at once (:meth:`kill`)."""

    def __init__(self, runs: Sequence[ReplayRun], out_dir: str | Path, *, fmt: str = "png",
                 names: Sequence[str] = NAMES, fork: bool | None = None) -> None:
        from hri_tools.plotting import check_format

        check_format(fmt)
        self._runs, self._out, self._fmt = list(runs), Path(out_dir), fmt
        self._names = tuple(n for n in NAMES if n in names)
        self._joint_names = chain_joint_names(self._runs[0])
        self._children: list[Forked] = []
        if not (can_fork() if fork is None else fork):
            return
        self._out.mkdir(parents=True, exist_ok=True)
        try:
            for group in GROUPS:
                share = tuple(n for n in self._names if n in group)
                if share:
                    self._children.append(Forked(_draw, self._runs, self._out, share, fmt,
                                                 self._joint_names))
        except BaseException:  # a fork that fails: the ones before it end too
            self.kill()
            raise

    @property
    def forked(self) -> bool:
        """Whether children draw the figures (else :meth:`wait` draws them here)."""
        return bool(self._children)

    @property
    def pids(self) -> list[int]:
        """The children's process ids (none once waited for or killed)."""
        return [c.pid for c in self._children]

    def __enter__(self) -> FigureFork:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is not None:
            self.kill()
        else:
            for c in self._children:  # never waited for: let them finish
                c.reap(float("inf"))
            self._children = []

    def wait(self) -> list[Path]:
        """The figures' paths, in :data:`NAMES` order, once every child has answered
        (drawn here when nothing was forked)."""
        if not self._children:
            return plot_replay(self._runs, self._out, fmt=self._fmt, names=self._names,
                               joint_names=self._joint_names)
        got: dict[str, Path] = {}
        try:
            for c in self._children:
                got.update((Path(p).stem, Path(p)) for p in c.result())
        finally:
            self.kill()  # the others, when one failed (none left otherwise)
        return [got[n] for n in self._names]

    def kill(self, grace_s: float = 5.0) -> None:
        """End the children now (SIGTERM, which lets each remove its temporary file,
        then SIGKILL after ``grace_s`` s) and reap them."""
        end_all(self._children, grace_s)
        self._children = []
