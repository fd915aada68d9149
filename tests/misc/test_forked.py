"""``hri_tools/forked.py``: a child's value or exception comes back through its pipe; an
interrupt while waiting leaves the child to :func:`end_all` (ended and reaped, its pipe
closed once); a child is waited for once."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from hri_tools.errors import CheckFailedError, InputError
from hri_tools.forked import ChildError, Forked, can_fork, end_all
from tests.faults.forked import alive

pytestmark = pytest.mark.skipif(not can_fork(), reason="forks on Linux only")


def _value(n: int) -> np.ndarray:
    return np.arange(n, dtype=float) * 0.5


def _fails() -> None:
    raise InputError("bad input in the child")


def _sleeps() -> None:
    time.sleep(60)


def test_the_value_comes_back_once() -> None:
    child = Forked(_value, 100_000)  # 800 kB: more than a pipe holds
    np.testing.assert_array_equal(child.result(), _value(100_000))
    with pytest.raises(ChildError, match="already waited for"):
        child.result()
    with pytest.raises(ChildProcessError):
        os.waitpid(child.pid, os.WNOHANG)  # reaped


def test_the_exception_comes_back_as_is() -> None:
    with pytest.raises(InputError, match=r"^bad input in the child$"):
        Forked(_fails).result()


def test_an_interrupt_while_waiting_leaves_the_child_to_end_all() -> None:
    child = Forked(_sleeps)

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, 0.2)
    try:
        with pytest.raises(KeyboardInterrupt):
            child.result()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    t0 = time.monotonic()
    end_all([child])  # SIGTERM: the child unwinds at once; its pipe is not closed twice
    assert time.monotonic() - t0 < 4
    with pytest.raises(ChildProcessError):
        os.waitpid(child.pid, os.WNOHANG)
    end_all([child])  # again: nothing left to do


def test_the_child_ignores_ctrl_c() -> None:
    child = Forked(_value, 3)
    os.kill(child.pid, signal.SIGINT)
    np.testing.assert_array_equal(child.result(), _value(3))


def test_a_child_ends_when_its_caller_is_killed(tmp_path) -> None:
    """The caller killed outright (SIGKILL: no handler runs): its child gets SIGTERM
    (it would sleep a minute otherwise; no pipe of this test is left open to it)."""
    import subprocess
    import sys

    pid_file = tmp_path / "pid"
    script = ("import os, signal, sys, time\n"
              "from hri_tools.forked import Forked\n"
              "child = Forked(time.sleep, 60)\n"
              f"open({str(pid_file)!r}, 'w').write(str(child.pid))\n"
              "os.kill(os.getpid(), signal.SIGKILL)\n")
    r = subprocess.run([sys.executable, "-c", script], stdin=subprocess.DEVNULL,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=60)
    assert r.returncode == -signal.SIGKILL
    pid = int(pid_file.read_text())
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        if not alive(pid):  # a zombie counts as ended: PID 1 here reaps up to 2 s later
            break
        time.sleep(0.02)
    else:
        os.kill(pid, signal.SIGKILL)
        raise AssertionError(f"the child {pid} outlived its caller")


def test_a_child_stopped_alone_is_an_error_in_the_caller() -> None:
    """SIGTERM to the child only (not to the command): its unwinding is not the
    caller's exit (it was SystemExit(143) there), but a ChildError naming it."""
    child = Forked(time.sleep, 30)
    time.sleep(0.2)  # its handlers installed
    os.kill(child.pid, signal.SIGTERM)
    with pytest.raises(ChildError, match=rf"the child {child.pid} was stopped"):
        child.result()


class _RefusedError(CheckFailedError):
    def __init__(self, n: int, what: str) -> None:  # not the message alone: not picklable
        super().__init__(f"check {n} on {what} failed")


def _check_fails() -> None:
    raise _RefusedError(3, "the log")


def test_a_failed_check_stays_a_failed_check() -> None:
    """An exception that does not pickle comes back as its kind: a failed check (exit 1,
    "check failed") stays one."""
    with pytest.raises(CheckFailedError, match="check 3 on the log failed"):
        Forked(_check_fails).result()
