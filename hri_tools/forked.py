"""Work done in a forked child of this process: ``fork``, call a function there, and
hand its pickled result, or its exception, back on a pipe.

A child is a copy of the caller at the fork: it holds the caller's data already
(nothing is pickled but the answer), writes files under the caller's output policy
(:mod:`hri_tools.atomic`, a context variable the fork copies) and ends with
``os._exit`` (no atexit handler, no flush of the caller's buffers). Ctrl-C is the
caller's: a child ignores SIGINT, and the caller ends its children with SIGTERM
(:func:`end_all`), which unwinds them (a temporary file is removed) before it
removes its own outputs. Signals are blocked across the fork, so that a child never
runs the caller's handlers; a child gets SIGTERM too when the caller dies (Linux's
``PR_SET_PDEATHSIG``: a caller killed outright leaves no child working for nobody).

Forking is used only where it is safe (:func:`can_fork`): on Linux (macOS forks
unsafely past its system frameworks, Windows has no fork), unless ``HRI_FORK=0`` is
set, and, for work that runs numba's parallel kernels, only before this process has
started numba's thread pool (numba's OpenMP layer does not survive a fork). Where it
is not, the callers do the same work in this process: the same results.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from hri_tools.errors import CheckFailedError, HriError, InputError

#: Environment switch: ``0`` forks nothing (figures and ``--compare`` runs in this process).
ENV = "HRI_FORK"

_SIGNALS = {signal.SIGINT, signal.SIGTERM}


class ChildError(HriError):
    """A forked child ended without an answer (killed, or it crashed)."""


def numba_threads_started() -> bool:
    """Whether numba's thread pool runs in this process (unknown: True)."""
    parallel = sys.modules.get("numba.np.ufunc.parallel")
    return parallel is not None and bool(getattr(parallel, "_is_initialized", True))


def can_fork(*, numba_threads: bool = False) -> bool:
    """Whether work is forked here: Linux, not ``HRI_FORK=0``, and with
    ``numba_threads`` (work that runs parallel kernels) numba's pool not started yet."""
    if not (sys.platform.startswith("linux") and hasattr(os, "fork")):
        return False
    if os.environ.get(ENV, "1") == "0":
        return False
    return not (numba_threads and numba_threads_started())


def _portable(exc: BaseException) -> BaseException:
    """``exc`` if it survives pickling, else one of its kind that does (its message and
    ``path``/``topic``/``field`` kept; InputError: exit 2, CheckFailedError and
    HriError: exit 1)."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # a constructor with other arguments than the message
        pass
    kind = next((k for k in (InputError, CheckFailedError, HriError) if isinstance(exc, k)),
                ChildError)
    out = kind(str(exc) if kind is not ChildError else f"{type(exc).__name__}: {exc}")
    for name in ("path", "topic", "field"):
        if hasattr(exc, name):
            setattr(out, name, getattr(exc, name))
    return out


def _terminate(signum: int, frame: object) -> NoReturn:
    raise SystemExit(128 + signum)


#: prctl(2)'s option that sends the child a signal when its parent dies (Linux).
_PR_SET_PDEATHSIG = 1


def _end_with_parent(parent: int) -> None:
    """SIGTERM to this child when ``parent`` dies (a caller killed with SIGKILL leaves
    no child replaying or drawing for nobody); already gone: SIGTERM now."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM))
    if os.getppid() != parent:  # it died before prctl took effect
        os.kill(os.getpid(), signal.SIGTERM)


def _child(fd: int, fn: Callable[..., Any], args: tuple[Any, ...],
           mask: set[signal.Signals], parent: int) -> NoReturn:
    """A child's life: ``fn(*args)``, the answer on ``fd``, exit (never returns)."""
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, _terminate)
        _end_with_parent(parent)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        try:
            reply: tuple[str, Any] = ("ok", fn(*args))
        except BaseException as exc:  # any, SIGTERM too: raised in the caller
            reply, code = ("error", _portable(exc)), 1
        with os.fdopen(fd, "wb") as answer:
            answer.write(pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL))
    except BaseException:  # the caller is gone (a broken pipe), or SIGTERM while answering
        code = 1
    finally:
        os._exit(code)


class Forked:
    """``fn(*args)`` in a forked child, started at construction; :meth:`result` waits
    for its answer (the child's exception is raised there)."""

    def __init__(self, fn: Callable[..., Any], *args: Any) -> None:
        r, w = os.pipe()
        sys.stdout.flush()  # nothing buffered is written twice
        sys.stderr.flush()
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
        parent = os.getpid()
        try:
            pid = os.fork()
        except BaseException:  # no process to be had (EAGAIN, ENOMEM)
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
            os.close(r)
            os.close(w)
            raise
        if pid == 0:
            try:
                os.close(r)
                _child(w, fn, args, old, parent)
            finally:
                os._exit(1)  # the child never returns into the caller's code
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
        os.close(w)
        self.pid, self._fd = pid, r
        self._done = False

    def result(self) -> Any:
        """The child's return value, once it has answered and ended."""
        if self._done:
            raise ChildError(f"the child {self.pid} was already waited for")
        fd, self._fd = self._fd, -1  # closed by the file, whatever happens
        with os.fdopen(fd, "rb") as f:
            try:  # from the pipe: the answer is not held twice
                kind, value = pickle.load(f)
            except Exception:  # no answer: killed, or it crashed before answering
                kind, value = "lost", None
        _, status = os.waitpid(self.pid, 0)
        self._done = True
        if kind == "lost":
            raise ChildError(f"the child {self.pid} ended without an answer "
                             f"({_status(status)})")
        if kind == "error":
            if not isinstance(value, Exception):  # SIGTERM sent to the child alone
                raise ChildError(f"the child {self.pid} was stopped "
                                 f"({type(value).__name__}: {value})")
            raise value
        return value

    def terminate(self) -> None:
        """Ask the child to end (SIGTERM: it unwinds)."""
        if not self._done:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGTERM)

    def reap(self, deadline: float) -> None:
        """Wait for the child until ``deadline`` (``time.monotonic``), then SIGKILL it."""
        if self._done:
            return
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1
        while os.waitpid(self.pid, os.WNOHANG) == (0, 0):
            if time.monotonic() > deadline:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
                break
            time.sleep(0.01)
        self._done = True


def end_all(children: Sequence[Forked], grace_s: float = 5.0) -> None:
    """End ``children`` now (an interrupt, an error elsewhere): SIGTERM to each, then
    SIGKILL to any still running after ``grace_s`` s; every one reaped."""
    for c in children:
        c.terminate()
    deadline = time.monotonic() + grace_s
    for c in children:
        c.reap(deadline)


def _status(status: int) -> str:
    if os.WIFSIGNALED(status):
        return f"signal {os.WTERMSIG(status)}"
    return f"exit {os.WEXITSTATUS(status)}"
