"""Atomic output, and the one output guard every command goes through.

A file is written to a temporary name beside its target, then renamed onto it;
a folder of files (a replay output) is written into a temporary sibling folder,
renamed at the end. Before anything is written, :func:`check_output` refuses an
output that is one of the inputs (or, for a folder, holds one), an output that
exists (unless ``force``), and a path that cannot be created (under a file, in
``/proc``). An interrupted run never leaves a file under its final name: what
was written is kept as ``<name>.partial`` (:func:`interrupted_output`).

The CLI sets the :func:`output_policy` for the duration of a command, so every
:func:`atomic_path` in the library checks against the same inputs and ``force``.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from hri_tools.errors import InputError


class OutputError(InputError):
    """An output path is refused: it is an input, it exists, or it cannot be created."""

    def __init__(self, path: str | Path, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = str(path)


class OutputInterrupted(KeyboardInterrupt):
    """SIGINT/SIGTERM stopped a command; ``partials`` are the unfinished outputs kept."""

    def __init__(self, partials: Sequence[Path]) -> None:
        self.partials = [Path(p) for p in partials]
        super().__init__(interrupted_message(self.partials))


def partial_name(path: str | Path) -> Path:
    """``<path>.partial``: where an unfinished output is kept (the log writer's rule,
    :func:`hri_tools.logs.writer.partial_path`, for every output)."""
    from hri_tools.logs.writer import partial_path

    return partial_path(path)


def interrupted_message(partials: Sequence[Path]) -> str:
    """The one line printed for an interrupted command: where each partial is, how to
    recover it."""
    from hri_tools.logs.writer import PARTIAL_SUFFIX

    if not partials:
        return "interrupted; no partial output kept (an output is either complete or absent)"
    parts = []
    for p in partials:
        if p.is_dir():
            logs = sorted(p.glob(f"*.mcap{PARTIAL_SUFFIX}")) + sorted(p.glob("*.mcap"))
            how = (f" (recover its log: hri doctor {logs[0]} --recover OUT.mcap)"
                   if logs else "")
            parts.append(f"partial output kept in {p}/{how}")
        elif p.name.endswith(".mcap" + PARTIAL_SUFFIX):
            parts.append(f"partial log kept at {p} (recover it: hri doctor {p} "
                         f"--recover OUT.mcap)")
        else:
            parts.append(f"partial output kept at {p}")
    return "interrupted; " + "; ".join(parts)


# -- the guard ---------------------------------------------------------------------------

@dataclass(frozen=True)
class OutputPolicy:
    """What a command may overwrite: nothing that exists unless ``force``; never an input."""

    force: bool = True
    inputs: tuple[Path, ...] = ()


_POLICY: contextvars.ContextVar[OutputPolicy | None] = contextvars.ContextVar(
    "hri_output_policy", default=None)


@contextlib.contextmanager
def output_policy(*, force: bool, inputs: Iterable[str | Path | None] = ()
                  ) -> Iterator[OutputPolicy]:
    """Within the block, every :func:`atomic_path` refuses the ``inputs`` and, unless
    ``force``, an existing target."""
    policy = OutputPolicy(force, tuple(Path(p) for p in inputs if p is not None))
    token = _POLICY.set(policy)
    try:
        yield policy
    finally:
        _POLICY.reset(token)


def _same_file(a: Path, b: Path) -> bool:
    if a.resolve() == b.resolve():
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.resolve().relative_to(folder.resolve())
    except ValueError:
        return False
    return True


def _check_creatable(target: Path) -> None:
    """The first existing ancestor of ``target`` is a folder we can create files in."""
    parent = target.parent
    while not parent.exists():
        if parent == parent.parent:
            break
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        raise OutputError(target, f"cannot be created: {parent} is a file, not a folder")
    resolved = target.resolve()
    if resolved.parts[:2] in (("/", "proc"), ("/", "sys"), ("/", "dev")):
        raise OutputError(target, f"cannot write under /{resolved.parts[1]}")
    try:  # a real probe: permissions, read-only mounts, pseudo file systems
        probe = tempfile.mkdtemp(prefix=".hri-probe-", dir=parent)
    except OSError as exc:
        raise OutputError(target, f"cannot be created in {parent}: "
                                  f"{exc.strerror or exc}") from None
    os.rmdir(probe)


def check_output(target: str | Path, *, inputs: Iterable[str | Path | None] = (),
                 force: bool = False, folder: bool = False) -> Path:
    """Refuse ``target`` as an output: one of ``inputs`` (or, for a ``folder``, holding
    one), existing without ``force``, or not creatable. Returns it as a Path.

    A folder that exists but is empty is not an overwrite.
    """
    target = Path(target)
    for src in inputs:
        if src is None:
            continue
        src = Path(src)
        if not src.exists():
            continue
        if target.resolve() == src.resolve() or (target.exists() and _same_file(target, src)):
            raise OutputError(target, f"is the input {src}; write the output elsewhere")
        if folder and _inside(src, target):
            raise OutputError(target, f"holds the input {src}; write the output elsewhere")
    if target.exists():
        if folder and not target.is_dir():
            raise OutputError(target, "exists and is a file, not a folder")
        if not folder and target.is_dir():
            raise OutputError(target, "is a folder, not a file")
        if not (target.is_dir() or target.is_file()):  # a device, a FIFO, a socket
            raise OutputError(target, "exists and is not a regular file")
        if not force and not (folder and not any(target.iterdir())):
            raise OutputError(target, "exists; pass --force to overwrite it")
    _check_creatable(target)
    return target


# -- atomic files ------------------------------------------------------------------------

@contextlib.contextmanager
def atomic_path(target: str | Path, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``target``; on success rename it onto ``target``.

    On an exception the temporary file is removed and ``target`` is untouched.
    Under an :func:`output_policy`, ``target`` is checked by :func:`check_output`
    first and again (existence) just before the rename.
    """
    target = Path(target)
    policy = _POLICY.get()
    if policy is not None:
        check_output(target, inputs=policy.inputs, force=policy.force)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix or ".tmp",
                                   dir=target.parent)
    except OSError as exc:
        raise OutputError(target, f"cannot be created: {exc.strerror or exc}") from None
    os.close(fd)
    tmp_path = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)  # as an ordinary open() would, not mkstemp's 0600
    try:
        yield tmp_path
        if policy is not None and not policy.force and target.exists():
            raise OutputError(target, "appeared while writing; pass --force to overwrite it")
        os.replace(tmp_path, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def write_text(target: str | Path, text: str) -> Path:
    """Atomically write ``text`` to ``target``."""
    with atomic_path(target) as tmp:
        tmp.write_text(text)
    return Path(target)


def write_bytes(target: str | Path, data: bytes) -> Path:
    """Atomically write ``data`` to ``target``."""
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)
    return Path(target)


# -- interruption ------------------------------------------------------------------------

def _identity(path: Path) -> tuple[int, int, int] | None:
    try:
        st = path.stat()
    except OSError:
        return None
    return (st.st_dev, st.st_ino, st.st_mtime_ns)


@contextlib.contextmanager
def interrupted_output(targets: Sequence[str | Path]) -> Iterator[None]:
    """On KeyboardInterrupt (SIGINT, or SIGTERM through the CLI's handler) in the block,
    also one a C extension hands on wrapped (:func:`wrapped_interrupt`), move each of
    ``targets`` written during the block to ``<name>.partial`` and raise
    :class:`OutputInterrupted` naming every partial kept.

    The log writer finishes an interrupted recording before the exception reaches
    here; whether it renamed the file onto its final name or kept it as ``.partial``,
    it ends as ``.partial``.
    """
    paths = [Path(t) for t in targets]
    before = {p: _identity(p) for p in paths}

    def kept() -> list[Path]:
        out = []
        for p in paths:
            part = partial_name(p)
            now = _identity(p)
            if now is not None and now != before[p] and not p.is_dir() and not part.exists():
                os.replace(p, part)
            if part.exists() and _identity(part) is not None:
                out.append(part)
        return out

    try:
        yield
    except OutputInterrupted:
        raise
    except BaseException as exc:
        inner = exc if isinstance(exc, KeyboardInterrupt) else wrapped_interrupt(exc)
        if inner is None:
            raise
        raise OutputInterrupted(kept()) from inner


def wrapped_interrupt(exc: BaseException) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt (SIGINT, SIGTERM through a handler) behind ``exc`` when a
    signal handler raised it inside a C extension's call back into Python, which
    hands it on wrapped: a ``SystemError`` ("returned a result with an exception set":
    numba's dispatcher unpickling a constant) or an ``ImportError`` (an extension
    loading); None for any other exception."""
    if isinstance(exc, (SystemError, ImportError)):
        inner = exc.__cause__ or exc.__context__
        if isinstance(inner, KeyboardInterrupt):
            return inner
    return None


# -- atomic folders ----------------------------------------------------------------------

def _sibling(target: Path, tag: str) -> Path:
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.{tag}-", dir=target.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # as mkdir would, not mkdtemp's 0700
    return tmp


@contextlib.contextmanager
def staged_folders(targets: Sequence[str | Path], *, force: bool = False
                   ) -> Iterator[dict[Path, Path]]:
    """Yield ``{target: temporary sibling folder}``; write each target's files into its
    temporary folder. On success each target appears at once, complete (an old
    target, allowed by ``force``, is replaced only then); on an error nothing
    appears; on an interrupt (:func:`wrapped_interrupt` too) each non-empty temporary
    folder is kept as ``<target>.partial`` and :class:`OutputInterrupted` names it.
    """
    staged: dict[Path, Path] = {}
    try:
        for t in targets:
            t = Path(t)
            t.parent.mkdir(parents=True, exist_ok=True)
            staged[t] = _sibling(t, "tmp")
    except OSError as exc:
        for tmp in staged.values():
            shutil.rmtree(tmp, ignore_errors=True)
        raise OutputError(Path(t), f"cannot be created: {exc.strerror or exc}") from None
    def kept() -> list[Path]:
        out = []
        for t, tmp in staged.items():
            part = partial_name(t)
            if tmp.exists() and any(tmp.iterdir()) and not part.exists():
                os.replace(tmp, part)
                out.append(part)
            else:
                shutil.rmtree(tmp, ignore_errors=True)
        return out

    try:
        yield staged
    except BaseException as exc:
        inner = exc if isinstance(exc, KeyboardInterrupt) else wrapped_interrupt(exc)
        if inner is not None:
            raise OutputInterrupted(kept()) from inner
        for tmp in staged.values():
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    for t, tmp in staged.items():
        _commit_folder(tmp, t, force=force)


def _commit_folder(tmp: Path, target: Path, *, force: bool) -> None:
    old = None
    if target.exists():
        if not force and any(target.iterdir()):
            shutil.rmtree(tmp, ignore_errors=True)
            raise OutputError(target, "appeared while writing; pass --force to overwrite it")
        old = _sibling(target, "old")
        os.replace(target, old / target.name)
    os.replace(tmp, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
