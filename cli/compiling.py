"""Say so when numba compiles a kernel: one line on stderr, then a spinner.

``scripts/setup.sh`` warms the kernel cache (``python -m cli.warmup``), so a
command normally loads every kernel from the cache and this says nothing. When a
kernel must compile anyway (a cleared cache, a new signature, another machine),
numba fires its ``numba:compile`` event, which only a real compilation fires (a
cache load does not): the first one prints "compiling kernels for this machine,
first run only" and every compilation shows a spinner until it ends.

numba is not imported for this: the listener is installed when a command imports
numba (a one-shot import hook), so commands that never use it pay nothing.

A forked child of the command (``hri_tools.forked``: a ``--compare`` run) says
nothing: the command speaks for it, once, and a spinner from two processes would
garble the terminal. Both compile the same kernels at the same time, so the
command's line covers the child's compiling too.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Iterator, Sequence
from typing import Any

from rich.console import Console

from hri_tools.kernel_cache import AfterImport

MESSAGE = "compiling kernels for this machine, first run only"


class _Notice:
    """The ``numba:compile`` listener: the line once, a spinner while compiling."""

    def __init__(self, console: Console) -> None:
        self.console = console
        self.depth = 0
        self.said = False
        self.quiet = False  # in a forked child: nothing on the terminal
        self.status: Any = None
        self.lock = threading.Lock()
        self.listener: Any = None

    def install(self) -> None:
        from numba.core import event

        notice = self

        class Listener(event.Listener):
            def on_start(self, _event: Any) -> None:
                notice.start()

            def on_end(self, _event: Any) -> None:
                notice.end()

        self.listener = Listener()
        event.register("numba:compile", self.listener)

    def uninstall(self) -> None:
        if self.listener is not None:
            from numba.core import event

            with contextlib.suppress(ValueError):  # never registered (numba's import failed)
                event.unregister("numba:compile", self.listener)
            self.listener = None
        self.stop()

    def start(self) -> None:
        with self.lock:
            self.depth += 1
            if self.depth > 1:
                return
            if self.quiet:
                return
            if not self.said:
                self.said = True
                # written directly: on a closed stderr (a broken pipe) rich's print
                # would point stdout at /dev/null and exit, in the middle of numba
                with contextlib.suppress(OSError, ValueError):
                    self.console.file.write(f"hri: {MESSAGE}\n")
                    self.console.file.flush()
            if self.console.is_terminal:
                self.status = self.console.status("compiling kernels…", spinner="dots")
                self.status.start()

    def end(self) -> None:
        with self.lock:
            self.depth = max(0, self.depth - 1)
            if self.depth == 0:
                self.stop()

    def stop(self) -> None:
        if self.status is not None:
            with contextlib.suppress(OSError):
                self.status.stop()
            self.status = None


#: The notices of the blocks running now (a forked child silences them).
_ACTIVE: list[_Notice] = []


def _silence_in_child() -> None:
    for notice in _ACTIVE:
        notice.quiet = True
        notice.status = None  # the spinner's thread is the parent's


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_silence_in_child)


@contextlib.contextmanager
def compile_notice(console: Console) -> Iterator[_Notice]:
    """Report numba compilations on ``console`` (stderr) while the block runs."""
    notice = _Notice(console)
    _ACTIVE.append(notice)
    hook: AfterImport | None = None
    if "numba" in sys.modules:
        notice.install()
    else:
        hook = AfterImport("numba", notice.install)
        sys.meta_path.insert(0, hook)
    try:
        yield notice
    finally:
        _ACTIVE.remove(notice)
        if hook is not None:
            with contextlib.suppress(ValueError):
                sys.meta_path.remove(hook)
        notice.uninstall()


# -- what was compiled: for tests/cli/test_warmup.py and benchmarks/bench_cli.py ------

Kernel = tuple[str, str, str]  # (module, qualified name, signature)


def kernel_signatures(prefix: str = "hri_tools") -> set[Kernel]:
    """Every signature that numba's dispatchers hold (compiled here or loaded from the
    cache) over the loaded modules under ``prefix``: what this process asked for,
    whatever the state of the cache."""
    if "numba" not in sys.modules:
        return set()
    from numba.core.dispatcher import Dispatcher

    found: set[Kernel] = set()
    for name, module in list(sys.modules.items()):
        if module is None or not (name == prefix or name.startswith(prefix + ".")):
            continue
        for obj in list(vars(module).values()):
            if isinstance(obj, Dispatcher):
                found.update((obj.py_func.__module__, obj.py_func.__qualname__, str(sig))
                             for sig in obj.signatures)
    return found


@contextlib.contextmanager
def compiles_recorded() -> Iterator[list[str]]:
    """The qualified names of the kernels numba compiles (not loads) while the block
    runs, appended to the yielded list."""
    from numba.core import event

    compiled: list[str] = []

    class Recorder(event.Listener):
        def on_start(self, e: Any) -> None:
            compiled.append(e.data["dispatcher"].py_func.__qualname__)

        def on_end(self, _e: Any) -> None:
            pass

    recorder = Recorder()
    event.register("numba:compile", recorder)
    try:
        yield compiled
    finally:
        event.unregister("numba:compile", recorder)


def probe(argv: Sequence[str]) -> dict[str, Any]:
    """Run ``hri ARGV`` (or ``warmup [--step NAME ...]``: the warm-up) in this process
    and say what it compiled: exit code, compiled names, every kernel signature used,
    wall seconds."""
    import time

    t0 = time.perf_counter()
    with compiles_recorded() as compiled:
        if argv[:1] == ["warmup"]:
            from cli.warmup import main as warm

            code = warm(list(argv[1:]))
        else:
            from cli import common
            from cli.main import hri

            code = common.run(hri, list(argv))
    return {"code": code, "compiled": compiled,
            "kernels": sorted(map(list, kernel_signatures())),
            "s": time.perf_counter() - t0}


if __name__ == "__main__":
    # python -m cli.compiling ARGS...: one JSON line on stdout (the command's own
    # output before it)
    import json

    print(json.dumps(probe(sys.argv[1:])))
